"""The tensile-test kernel: a band pulled along a prescribed length history."""

from __future__ import annotations

import numpy as np
from numba import njit

from tethernet_gym.kernels_forces import stitch_force


@njit(cache=True, error_model="numpy")
def band_force_series(length, rate, s_rest, s_break, s_k, s_c, force, broken_count, elastic):
    """Force of one band along a prescribed length history, by the net's stitch law.

    ``length`` and ``rate`` are the band length L_AB(t) and dL_AB/dt at each sample; stitch
    arrays are (N_xi,). Fills ``force``, the number of broken stitches and the elastic
    energy of the unbroken stitches at each sample.
    """
    n_st = s_rest.shape[0]
    broken = np.zeros(n_st, dtype=np.bool_)
    nb = 0
    for t in range(length.shape[0]):
        fb = 0.0
        el = 0.0
        for k in range(n_st):
            f, _, brk = stitch_force(
                length[t], rate[t], s_rest[k], s_break[k], s_k[k], s_c[k], broken[k]
            )
            if brk:
                broken[k] = True
                nb += 1
            else:
                fb += f
                if not broken[k] and length[t] > s_rest[k]:
                    el += 0.5 * s_k[k] * (length[t] - s_rest[k]) ** 2
        force[t] = fb
        broken_count[t] = nb
        elastic[t] = el
