"""The multiquadric RBF surrogate of RBFBS (paper eqs. (15)-(19)), guarded against
ill-conditioning.

The paper's basis is ``phi(r) = sqrt(c^2 + r^2)`` (eq. 16), with ``c = 0.8``. We fit it with
scipy's ``RBFInterpolator(kernel="multiquadric", epsilon=1/c, degree=0)``. scipy's multiquadric
is ``-sqrt(1 + (eps r)^2)``; with ``eps = 1/c`` that is ``-(1/c) sqrt(c^2 + r^2)``, the paper's
basis up to the constant factor ``-1/c``, which the fitted weights absorb (the interpolant is
the same function). ``degree=0`` adds a constant term to eq. (15) (with the usual
orthogonality condition on the weights); the multiquadric is conditionally positive definite
of order 1, so this is the standard well-posed form, and it also makes the model invariant to a
shift of the data. ``c`` has meaning only relative to the input scale: inputs are in the unit
box ``[0, 1]^d`` (RBFBS scales them), as the paper's value 0.8 suggests for its 0..10 designs.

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

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.spatial import cKDTree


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
    """

    SMOOTHING_LADDER = (1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2)

    def __init__(self, U: np.ndarray, y: np.ndarray, c: float = 0.8,
                 merge_distance: float = 1e-12, rtol: float = 1e-6) -> None:
        U = np.asarray(U, dtype=float)
        y = np.asarray(y, dtype=float)
        if len(U) < 2:
            raise ValueError(f"U: an RBF needs at least 2 points, got {len(U)}")
        if c <= 0:
            raise ValueError(f"c: the shape parameter must be > 0, got {c!r}")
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

    def _make(self, smoothing: float) -> RBFInterpolator | None:
        try:
            model = RBFInterpolator(self.U, self.y, kernel="multiquadric", epsilon=1.0 / self.c,
                                    degree=0, smoothing=smoothing)
        except (np.linalg.LinAlgError, ValueError):
            return None
        if not np.all(np.isfinite(model(self.U))):
            return None
        return model

    def _fit(self, rtol: float) -> RBFInterpolator:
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
