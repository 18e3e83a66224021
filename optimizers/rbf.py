"""The multiquadric RBF surrogate of RBFBS (paper eqs. (15)-(19)), guarded against
ill-conditioning.

The paper's basis is ``phi(r) = sqrt(c^2 + r^2)`` (eq. 16), with ``c = 0.8``. Two forms:

- ``form="paper"`` (default): the form of the paper's RBF toolbox. The system
  ``Phi w = y - mean(y)`` (eqs. 17-19 with the data centred) is solved and the mean is added
  back, ``s(x) = sum_i w_i phi(||x - x_i||) + mean(y)``; no polynomial tail, no side condition
  on the weights. The multiquadric matrix of distinct points is non-singular (Micchelli 1986),
  so the system is well posed. Solved here with ``scipy.linalg.solve`` (hand-written because
  scipy's ``RBFInterpolator`` insists on a polynomial tail for the multiquadric).
- ``form="constant"``: a constant term ``b`` with ``sum w = 0`` (the standard form for a
  conditionally positive definite kernel of order 1, scipy's
  ``RBFInterpolator(kernel="multiquadric", epsilon=1/c, degree=0)``; scipy's multiquadric is
  ``-sqrt(1 + (eps r)^2) = -(1/c) sqrt(c^2 + r^2)`` with ``eps = 1/c``, the paper's basis up to
  a factor the weights absorb). Not in the paper; kept as an option (it was this project's
  first reading).

Both interpolate the data and are invariant to a shift of the values; they differ away from
the data (the constant form's ``b`` is fitted, the paper's is the mean). ``c`` has meaning only
relative to the input scale: RBFBS passes unit-box coordinates by default (``c_scale``).

Guards, in order:

1. points closer than ``merge_distance`` to an earlier point are merged (the one with the lower
   value kept), because exact or near duplicates make the system singular;
2. the exact interpolant (smoothing 0, the paper's eq. 19) is kept if the solve succeeds, its
   weights are finite, and it reproduces the data to ``rtol`` of their range;
3. otherwise the fit is repeated with ``smoothing`` = 1e-12, 1e-10, ..., 1e-2 (a ridge on the
   kernel matrix, whose entries are of order one in the unit box) and the first finite fit is
   kept; ``smoothing`` records what was used.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.linalg import LinAlgWarning, solve
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

#: The two forms of eq. (15) (see the module docstring).
FORMS = ("paper", "constant")


class _CentredMultiquadric:
    """``sum_i w_i sqrt(c^2 + ||x - x_i||^2) + mean(y)`` with ``(Phi + s I) w = y - mean(y)``."""

    def __init__(self, U: np.ndarray, y: np.ndarray, c: float, smoothing: float) -> None:
        self.U, self.c = U, c
        self.mean = float(np.mean(y))
        Phi = np.sqrt(c**2 + cdist(U, U, "sqeuclidean"))
        if smoothing:
            Phi[np.diag_indices_from(Phi)] += smoothing
        with warnings.catch_warnings():
            warnings.simplefilter("error", LinAlgWarning)  # ill-conditioned: try the ladder
            self.w = solve(Phi, y - self.mean, assume_a="sym")

    def __call__(self, V: np.ndarray) -> np.ndarray:
        return np.sqrt(self.c**2 + cdist(V, self.U, "sqeuclidean")) @ self.w + self.mean


class RBFSurrogate:
    """``s(u, c)`` of paper eq. (15) on points ``U`` in the unit box with values ``y``.

    Parameters
    ----------
    U : array (n, d)
        Centres (evaluated points, unit box), finite values only.
    y : array (n,)
        Their values.
    c : float, default 0.8
        Shape parameter of ``sqrt(c^2 + r^2)`` (paper section V.C.3).
    merge_distance : float, default 1e-12
        Points closer than this (unit box, Euclidean) are merged before fitting.
    rtol : float, default 1e-6
        Accepted relative interpolation error of the exact fit before smoothing is tried.
    form : {"paper", "constant"}, default "paper"
        ``Phi w = y - mean(y)`` plus the mean (the paper's toolbox) or a constant with
        ``sum w = 0`` (see the module docstring).
    """

    SMOOTHING_LADDER = (1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2)

    def __init__(
        self,
        U: np.ndarray,
        y: np.ndarray,
        c: float = 0.8,
        merge_distance: float = 1e-12,
        rtol: float = 1e-6,
        form: str = "paper",
    ) -> None:
        U = np.asarray(U, dtype=float)
        y = np.asarray(y, dtype=float)
        if len(U) < 2:
            raise ValueError(f"U: an RBF needs at least 2 points, got {len(U)}")
        if c <= 0:
            raise ValueError(f"c: the shape parameter must be > 0, got {c!r}")
        if form not in FORMS:
            raise ValueError(f"form: expected one of {FORMS}, got {form!r}")
        self.form = form
        self.c = float(c)
        self.U, self.y = self._merge(U, y, merge_distance)
        self.smoothing = 0.0
        self.model = self._fit(rtol)

    @staticmethod
    def _merge(U: np.ndarray, y: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
        order = np.argsort(y, kind="stable")  # the better of two near duplicates survives
        U, y = U[order], y[order]
        pairs = cKDTree(U).query_pairs(r=tol, output_type="ndarray")
        if len(pairs) == 0:
            return U, y
        keep = np.ones(len(U), dtype=bool)
        keep[pairs.max(axis=1)] = False
        return U[keep], y[keep]

    def _make(self, smoothing: float) -> Any:
        try:
            if self.form == "paper":
                model: Any = _CentredMultiquadric(self.U, self.y, self.c, smoothing)
            else:
                model = RBFInterpolator(
                    self.U,
                    self.y,
                    kernel="multiquadric",
                    epsilon=1.0 / self.c,
                    degree=0,
                    smoothing=smoothing,
                )
        except (np.linalg.LinAlgError, ValueError, LinAlgWarning):
            return None
        if not np.all(np.isfinite(model(self.U))):
            return None
        return model

    def _fit(self, rtol: float) -> Any:
        model = self._make(0.0)
        if model is not None:
            scale = float(np.ptp(self.y)) or 1.0
            if np.max(np.abs(model(self.U) - self.y)) <= rtol * scale:
                return model
        for s in self.SMOOTHING_LADDER:
            model = self._make(s)
            if model is not None:
                self.smoothing = s
                return model
        raise np.linalg.LinAlgError("RBF fit failed for every smoothing in the ladder")

    def __call__(self, U: np.ndarray) -> np.ndarray:
        """Predicted values at the rows of ``U`` (unit box)."""
        return self.model(np.asarray(U, dtype=float).reshape(-1, self.U.shape[1]))
