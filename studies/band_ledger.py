"""Energy ledger of one deployment with the bands' dissipation split into breaking and damping.

The kernel's time series carries one ``dissipated_energy`` column for threads and stitches
together and a ``released_energy`` column for the elastic energy stitches hold when they
break. To split the bands' share without touching the kernel, this module reruns the
deployment with snapshots every few steps and integrates the stitch damping power of eq. (4)
from the band lengths: for each band, the unbroken stitches longer than their rest length
dissipate (f - Ks (L - l0k)) dL/dt with f = max(0, Ks (L - l0k) + Cs dL/dt), the kernel's own
bookkeeping, with dL/dt from central differences of the snapshots. Thread damping is the
rest of the dissipation column. The snapshot rate (``every`` steps) is the error knob: the
ledger reports the residual of the energy balance so that a reader can judge it.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import trapezoid

import tethernet_gym as tg
from tethernet_gym.kernel_inputs import band_stitches
from tethernet_gym.topology import net_topology


def _band_damping_energy(dep: tg.Deployment) -> tuple[float, float]:
    """(stitch damping energy as run, damping the printed eq. (4) would add along this run).

    The second number is a posteriori: eq. (4) as printed multiplies both of its terms by the
    history function and switches only the spring by the sign function, so every unbroken
    stitch damps, slack ones too; along the trajectory that was run, that adds Cs (dL/dt)^2
    for each slack unbroken stitch (no feedback on the motion).
    """
    cfg, snaps = dep.config, dep.snapshots
    topo = net_topology(cfg)
    s_rest, _, s_k, s_c = band_stitches(cfg, topo, dep.design)
    i, j = topo.band_nodes[:, 0], topo.band_nodes[:, 1]
    # the last snapshot repeats the end time when the run stops on a snapshot step
    keep = np.concatenate([[True], np.diff(snaps.t) > 0])
    t = snaps.t[keep]
    positions, broken = snaps.positions[keep], snaps.broken_stitches[keep]
    length = np.linalg.norm(positions[:, j] - positions[:, i], axis=2)  # (S, B)
    rate = np.gradient(length, t, axis=0)
    k_index = np.arange(cfg.n_stitches)
    power = np.zeros(len(t))
    slack_power = np.zeros(len(t))
    for b in range(topo.n_bands):
        if not np.any(s_k[b]):
            continue
        stretch = length[:, b, None] - s_rest[b][None, :]  # (S, N_xi)
        unbroken = k_index[None, :] >= broken[:, b, None]
        acting = unbroken & (stretch > 0)
        elastic = s_k[b][None, :] * stretch
        f = np.maximum(0.0, elastic + s_c[b][None, :] * rate[:, b, None])
        power += np.sum(np.where(acting, (f - elastic) * rate[:, b, None], 0.0), axis=1)
        slack = unbroken & (stretch <= 0)
        slack_power += np.sum(np.where(slack, s_c[b][None, :], 0.0), axis=1) * rate[:, b] ** 2
    return float(trapezoid(power, t)), float(trapezoid(slack_power, t))


def energy_ledger(cfg: tg.NetConfig, design, every: int = 5) -> dict:
    """Where the launch energy goes (J), for ``design`` on ``cfg``, one run (``cfg.seed``)."""
    dep = tg.simulate(design, cfg.replace(snapshot_interval=every * cfg.dt))
    s = dep.samples
    from tethernet_gym import kernels as K  # noqa: PLC0415

    band_damping, printed_extra = _band_damping_energy(dep)
    dissipated = float(s[-1, K.C_DISSIPATED])
    kinetic0, kinetic1 = float(s[0, K.C_KINETIC]), float(s[-1, K.C_KINETIC])
    # radial pilot kinetic energy at launch: what the net has to stop
    pilot_mass = cfg.pilot_mass
    radial0 = 4 * 0.5 * pilot_mass * float(s[0, K.C_PILOT_VXY]) ** 2
    ledger = {
        "kinetic_at_launch_J": kinetic0,
        "pilot_radial_kinetic_at_launch_J": radial0,
        "kinetic_at_end_J": kinetic1,
        "elastic_at_end_J": float(s[-1, K.C_ELASTIC]),
        "thread_damping_J": dissipated - band_damping,
        "band_damping_J": band_damping,
        "band_breaking_J": float(s[-1, K.C_RELEASED]),
        "external_work_J": float(s[-1, K.C_EXTERNAL_WORK]),
        "printed_eq4_extra_damping_J": printed_extra,
        "t_end_s": float(dep.metrics["t_end"]),
        "de_m": float(dep.metrics["de"]),
        "snapshot_steps": every,
    }
    out = (
        ledger["kinetic_at_end_J"]
        + ledger["elastic_at_end_J"]
        + dissipated
        + ledger["band_breaking_J"]
        - ledger["external_work_J"]
    )
    ledger["balance_residual_J"] = kinetic0 + float(s[0, K.C_ELASTIC]) - out
    bands = band_damping + ledger["band_breaking_J"]
    ledger["band_breaking_share"] = ledger["band_breaking_J"] / bands if bands > 0 else float("nan")
    return ledger
