"""Time steps: the stability bound of velocity Verlet and the split into slow and fast elements.

Bound: with K and C the stiffness and damping matrices of a set of elements, every thread
taut along its flat-net direction (and, for each band, the most stitches that can be taut at
once), omega^2 and gamma are the largest eigenvalues of M^-1/2 K M^-1/2 and M^-1/2 C M^-1/2.
An explicit scheme for x'' + gamma x' + omega^2 x = 0 is stable for
dt < 2 / (gamma / 2 + sqrt(omega^2 + gamma^2 / 4)): 2 / omega without damping, 2 / gamma for
a pure damper. Taking the worst omega and the worst gamma together makes the bound a little
conservative.

Multiple time stepping (``multiple_time_stepping=True``, the default): when the whole net's
bound is below ``dt``, the elements whose own bound (the same formula for the element and its
two end masses alone) is below ``FAST_FACTOR * dt`` are stiff. They are sub-cycled together
with every element that shares a node with one (the fast group), so that no slow force acts
on a stiff element's nodes: in r-RESPA a slow force reaches the fast nodes as two kicks per
outer step, and a tension-only mesh thread coming taut at a diagonal knot then excites the
stiff line in a way no substep count undoes (chen2019-stiff at outer dt = 1e-4 s: x*'s
ensemble-mean peak force converged to 441-444 N as the substeps grew, against 432 N at one
rate; with the buffer ring 434-438 N; studies.mts_sweep, docs/model.md). The rest (the soft
mesh away from the stiff lines, and the bands) must then be stable at ``dt`` by themselves,
and the fast group takes ``substeps = ceil(min(B_slow, 4 dt) / B_fast)`` inner steps: each
group runs at the same fraction of its own bound as the other, but the fast one never below a
quarter of its bound (omega dt <= 0.5, where the undamped energy error was 0.5 %). Two rates,
not one per element: every fast element shares the fastest one's sub-step (in the nets here
they are of one or two families).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from tethernet_gym.config import ConfigError, NetConfig
from tethernet_gym.topology import NetTopology, topology_for, topology_key

#: An element is fast when its own bound is below this many outer steps. An element's own
#: bound overestimates its bound in the net by up to sqrt(2) (a chain of equal masses), so
#: 2 leaves a margin.
FAST_FACTOR = 2.0
#: Sub-cycling pays when few elements are stiff: with more than this share of them too stiff
#: for dt (the stiff ones themselves, not their buffer ring), or more than MAX_SUBSTEPS inner
#: steps needed, dt itself is too large.
MAX_FAST_SHARE = 0.25
MAX_SUBSTEPS = 16


def max_taut_stitches(cfg: NetConfig) -> int:
    """How many stitches of a band can be taut at once: those with l0k < L < l0k + lsmax,
    spaced a * lsmax apart, so at most floor(1 / a) + 1 (and never more than N_xi)."""
    return min(cfg.n_stitches, int(math.floor(1.0 / cfg.stitch_lag + 1e-12)) + 1)


def band_constants(cfg: NetConfig, s_k: np.ndarray, s_c: np.ndarray) -> tuple[float, float]:
    """Stiffness and damping of the stiffest band with as many stitches taut as can be."""
    taut = max_taut_stitches(cfg)
    k_band = float(s_k.max(initial=0.0)) * taut
    c_band = float(s_c.max(initial=0.0)) * taut
    return round(k_band, 9), round(c_band, 9)


def single_rate_bound(cfg: NetConfig, s_k: np.ndarray, s_c: np.ndarray) -> float:
    """The bound of the whole net and its stiffest bands stepped at one rate (s)."""
    return _time_step_bound(topology_key(cfg), *band_constants(cfg, s_k, s_c))


@lru_cache(maxsize=64)
def _time_step_bound(key: NetConfig, band_stiffness: float, band_damping: float) -> float:
    topo = topology_for(key)
    return _group_bound(topo, np.ones(topo.n_elements, dtype=bool), band_stiffness, band_damping)


def _group_bound(
    topo: NetTopology, members: np.ndarray, band_stiffness: float, band_damping: float
) -> float:
    pairs = [topo.element_nodes[members]]
    stiff = [topo.element_stiffness[members]]
    damp = [topo.element_damping[members]]
    if band_stiffness > 0 or band_damping > 0:
        pairs.append(topo.band_nodes)
        stiff.append(np.full(topo.n_bands, band_stiffness))
        damp.append(np.full(topo.n_bands, band_damping))
    nodes = np.vstack(pairs)
    if nodes.shape[0] == 0:
        return math.inf
    inv_sqrt_m = 1.0 / np.sqrt(topo.masses)
    u = topo.flat_positions[nodes[:, 1]] - topo.flat_positions[nodes[:, 0]]
    uu = np.einsum("ea,eb->eab", u, u) / np.einsum("ea,ea->e", u, u)[:, None, None]
    omega2 = _largest_eigenvalue(nodes, np.concatenate(stiff), uu, inv_sqrt_m)
    gamma = _largest_eigenvalue(nodes, np.concatenate(damp), uu, inv_sqrt_m)
    if omega2 == 0 and gamma == 0:
        return math.inf
    return 2.0 / (0.5 * gamma + math.sqrt(omega2 + 0.25 * gamma * gamma))


#: Up to this many degrees of freedom the matrix is assembled dense and solved by LAPACK
#: (the chen2019 net has 312: about 10 ms, and no scipy.sparse import, 0.17 s, in a fresh
#: process's first call); larger nets use ARPACK on the sparse matrix.
DENSE_DOF = 1500


def _largest_eigenvalue(
    nodes: np.ndarray, coef: np.ndarray, uu: np.ndarray, inv_sqrt_m: np.ndarray
) -> float:
    """Largest eigenvalue of M^-1/2 A M^-1/2, A assembled from axial two-node elements."""
    if not np.any(coef):
        return 0.0
    n = inv_sqrt_m.shape[0]
    i3 = 3 * nodes[:, 0][:, None] + np.arange(3)
    j3 = 3 * nodes[:, 1][:, None] + np.arange(3)
    rows, cols, vals = [], [], []
    blocks = coef[:, None, None] * uu
    for a, b, sign in ((i3, i3, 1.0), (j3, j3, 1.0), (i3, j3, -1.0), (j3, i3, -1.0)):
        rows.append(np.repeat(a, 3, axis=1).ravel())
        cols.append(np.tile(b, (1, 3)).ravel())
        vals.append(sign * blocks.ravel())
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    w = np.repeat(inv_sqrt_m, 3)
    v = v * w[r] * w[c]
    if 3 * n <= DENSE_DOF:
        dense = np.zeros((3 * n, 3 * n))
        np.add.at(dense, (r, c), v)
        return max(float(np.linalg.eigvalsh(dense)[-1]), 0.0)
    from scipy.sparse import coo_matrix  # noqa: PLC0415  (scipy.sparse is slow to import)
    from scipy.sparse.linalg import eigsh  # noqa: PLC0415

    mat = coo_matrix((v, (r, c)), shape=(3 * n, 3 * n)).tocsr()
    # a fixed start vector keeps the bound (and its error message) deterministic; a seeded
    # random one, because a constant vector can be orthogonal to every leading mode
    start = np.random.default_rng(0).uniform(0.5, 1.5, 3 * n)
    value = eigsh(mat, k=1, which="LA", v0=start, return_eigenvectors=False)[0]
    return max(float(value), 0.0)


def element_bounds(topo: NetTopology) -> np.ndarray:
    """Each element's own bound: the formula above for it and its two end masses alone."""
    i, j = topo.element_nodes[:, 0], topo.element_nodes[:, 1]
    inv_mu = 1.0 / topo.masses[i] + 1.0 / topo.masses[j]
    omega2 = topo.element_stiffness * inv_mu
    gamma = topo.element_damping * inv_mu
    return 2.0 / (0.5 * gamma + np.sqrt(omega2 + 0.25 * gamma * gamma))


@dataclass(frozen=True, eq=False)
class TimeStepPlan:
    """How the kernel steps the net: elements in ``order`` (slow first), ``n_slow`` of them
    at dt, the rest at dt / ``substeps``; ``fast_nodes`` are their nodes; ``n_stiff`` of the
    fast elements are stiff themselves, the others their buffer ring."""

    order: np.ndarray
    n_slow: int
    substeps: int
    fast_nodes: np.ndarray
    slow_nodes: np.ndarray
    slow_bound: float
    fast_bound: float
    n_stiff: int = 0

    @property
    def n_fast(self) -> int:
        return self.order.shape[0] - self.n_slow


@dataclass(frozen=True)
class PlanOverride:
    """A change to the sub-cycling rule, for studies of the scheme itself
    (``studies.mts_sweep``), never for results: a fixed number of inner steps, or the stiff
    elements sub-cycled without their buffer ring (the scheme before the eleventh session)."""

    substeps: int | None = None
    buffer_ring: bool = True


_OVERRIDE = PlanOverride()


@contextmanager
def plan_override(substeps: int | None = None, buffer_ring: bool = True) -> Iterator[None]:
    """Within the block, every sub-cycled plan uses ``substeps`` inner steps (None: the rule's
    own) and, with ``buffer_ring=False``, sub-cycles the stiff elements alone."""
    global _OVERRIDE
    if substeps is not None and not 2 <= int(substeps) <= MAX_SUBSTEPS:
        raise ValueError(f"substeps: expected 2 .. {MAX_SUBSTEPS} or None, got {substeps!r}")
    previous, _OVERRIDE = _OVERRIDE, PlanOverride(substeps, bool(buffer_ring))
    try:
        yield
    finally:
        _OVERRIDE = previous


def time_step_plan(cfg: NetConfig, s_k: np.ndarray, s_c: np.ndarray) -> TimeStepPlan:
    """The plan for ``cfg`` with the stiffest of these stitches, or a ConfigError when dt is
    above what the scheme can take."""
    return _plan(
        topology_key(cfg),
        cfg.dt,
        cfg.multiple_time_stepping,
        *band_constants(cfg, s_k, s_c),
        _OVERRIDE,
    )


def single_rate_plan(topo: NetTopology, bound: float = math.nan) -> TimeStepPlan:
    """Every element at dt, in the topology's order."""
    return TimeStepPlan(
        np.arange(topo.n_elements, dtype=np.int64),
        topo.n_elements,
        1,
        np.zeros(0, np.int64),
        np.arange(topo.n_nodes, dtype=np.int64),
        bound,
        math.inf,
    )


@lru_cache(maxsize=64)
def _plan(
    key: NetConfig,
    dt: float,
    multiple: bool,
    k_band: float,
    c_band: float,
    override: PlanOverride = PlanOverride(),
) -> TimeStepPlan:
    topo = topology_for(key)
    n_el = topo.n_elements
    bound = _time_step_bound(key, k_band, c_band)
    everything = np.arange(n_el, dtype=np.int64)
    if bound >= dt:
        return single_rate_plan(topo, bound)
    if not multiple:
        raise ConfigError(
            f"dt={dt!r}: above the stability bound {bound:.3g} s of velocity Verlet for "
            f"this net and design (stiffest and most damped element); use dt <= {bound:.3g} "
            "or multiple_time_stepping=True"
        )
    stiff = element_bounds(topo) < FAST_FACTOR * dt
    if override.buffer_ring:
        fast = np.isin(topo.element_nodes, topo.element_nodes[stiff]).any(axis=1)
    else:
        fast = stiff
    slow_bound = _group_bound(topo, ~fast, k_band, c_band)
    fast_bound = _group_bound(topo, fast, 0.0, 0.0)
    substeps = override.substeps or max(2, math.ceil(min(slow_bound, 4.0 * dt) / fast_bound))
    if slow_bound < dt or stiff.sum() > MAX_FAST_SHARE * n_el or substeps > MAX_SUBSTEPS:
        raise ConfigError(
            f"dt={dt!r}: above the stability bound {bound:.3g} s of this net and design, and "
            f"sub-cycling cannot take it ({int(stiff.sum())} of {n_el} elements too stiff, at "
            f"most {MAX_FAST_SHARE:.0%}; {substeps} inner steps, at most {MAX_SUBSTEPS}; the "
            f"rest stable up to {slow_bound:.3g} s); use a smaller dt"
        )
    order = np.concatenate([everything[~fast], everything[fast]])
    fast_nodes = np.unique(topo.element_nodes[fast])
    slow_nodes = np.setdiff1d(np.arange(topo.n_nodes, dtype=np.int64), fast_nodes)
    return TimeStepPlan(
        order,
        int((~fast).sum()),
        int(substeps),
        fast_nodes,
        slow_nodes,
        slow_bound,
        fast_bound,
        int(stiff.sum()),
    )
