"""The energy dissipation band (EDB): where its stitches start and break, paper eqs. (1)-(2).

A band between two knots A and B is N_xi stitches in parallel ("semi-spring dampers", paper
section III.A and Fig. 7). With L0 the band length at which the first stitch starts to
stretch, L_Nxi the length at which the last one breaks, and a the lag fraction (the paper's
a%: stitch k+1 starts when stitch k has stretched by a * lsmax), every stitch can stretch by

    lsmax = (L_Nxi - L0) / (a (N_xi - 1) + 1)                              eq. (1)

before it breaks. Stitch k (k = 1 .. N_xi) is slack below its rest length

    l0k = L0 + (k - 1) a lsmax                                             eq. (2)

and breaks for good the first time the band length L_AB reaches l0k + lsmax; the last stitch
breaks at l0N + lsmax = L_Nxi. While unbroken and taut, stitch k pulls A and B together with

    f_k = Ks (L_AB - l0k) + Cs dL_AB/dt                                    eq. (4)

and the band's force is the sum over its stitches, eq. (5). We read the "semi-spring damper"
literally: a slack or broken stitch exerts nothing, and no stitch ever pushes (f_k >= 0).
Eq. (4) as printed multiplies both terms by the history function and switches only the spring
with the sign function, so it would put a damper on every unbroken stitch, slack ones too;
docs/model.md says why the text's reading is the one run. The force itself is evaluated in
:mod:`tethernet_gym.kernels`, shared by the net and the tensile test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BandGeometry:
    """Start length L0, end length L_Nxi (m), N_xi stitches and lag fraction a of one band."""

    start_length: float
    end_length: float
    n_stitches: int
    lag: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.start_length) or self.start_length < 0:
            raise ValueError(f"L0_m={self.start_length!r}: must be finite and >= 0")
        if not np.isfinite(self.end_length) or self.end_length <= self.start_length:
            raise ValueError(
                f"LN_m={self.end_length!r}: a band needs LN > L0 (L0_m={self.start_length!r})"
            )
        if int(self.n_stitches) != self.n_stitches or self.n_stitches < 1:
            raise ValueError(f"n_stitches={self.n_stitches!r}: must be an integer >= 1")
        if not 0 < self.lag <= 1:
            raise ValueError(f"a={self.lag!r}: the lag fraction must lie in (0, 1]")

    @property
    def max_stitch_stretch(self) -> float:
        """lsmax of eq. (1)."""
        return (self.end_length - self.start_length) / (self.lag * (self.n_stitches - 1) + 1)

    @property
    def stitch_rest_lengths(self) -> np.ndarray:
        """l0k of eq. (2), k = 1 .. N_xi."""
        k = np.arange(self.n_stitches)
        return self.start_length + k * self.lag * self.max_stitch_stretch

    @property
    def stitch_break_lengths(self) -> np.ndarray:
        """Band lengths at which each stitch breaks: l0k + lsmax."""
        return self.stitch_rest_lengths + self.max_stitch_stretch

    def quasi_static_energy(self, stitch_stiffness: float) -> float:
        """Elastic energy the band takes up, and releases as its stitches break (J)."""
        return 0.5 * self.n_stitches * stitch_stiffness * self.max_stitch_stretch**2
