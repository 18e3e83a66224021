"""Synthetic measurements with hidden effects: ``tethernet synth``.

``DATA.csv`` and ``DATA.json`` look like a real test's files and say nothing of what was
hidden; ``DATA.truth.json`` says it (effects, parameters, noise, seed, and the hidden
realisation: the folded net's perturbation, the stitches' break factors).

Realism:
* tensile: the crosshead pulls at ``pull_speed_m_per_s`` and its encoder gives the band
  length; the load cell samples at ``sample_rate_hz`` and loses ``drop_rate`` of its samples
  (a busy USB link); Gaussian force noise of ``noise`` N.
* deployment: a camera at ``frame_rate_hz`` (time stamps since launch) tracks the four pilot
  masses for ``duration_s``, drops ``drop_rate`` of its frames (lost frames or failed
  tracking, all four pilots at once), with Gaussian position noise of ``noise`` m on every
  coordinate. The folded net is never folded the same twice: its knots are perturbed by
  ``start_noise`` (hidden seed), so the data carry a chaos the model cannot replay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tethernet_gym.discrepancy import parameters as P
from tethernet_gym.discrepancy.data import DEPLOYMENT_COLUMNS
from tethernet_gym.discrepancy.effects import EFFECTS, Effect, Parameter, scatter_of
from tethernet_gym.discrepancy.offlibrary import OFF_LIBRARY, OffLibraryEffect
from tethernet_gym.discrepancy.parameters import fields_of, is_parameter
from tethernet_gym.io import write_csv_atomic, write_json_atomic

DEFAULTS = {
    "tensile": {"drop_rate": 0.005},
    "deployment": {
        "drop_rate": 0.02,
        "frame_rate_hz": 120.0,
        "duration_s": 2.0,
        "start_noise": 1.0e-3,
    },
}


@dataclass
class Hidden:
    """One hidden effect and its parameter values."""

    name: str
    values: dict
    off_library: bool


@dataclass
class SynthSpec:
    experiment: str
    effects: list[Hidden]
    noise: float
    seed: int
    config: dict = field(default_factory=dict)  # nominal overrides (TensileConfig or NetConfig)
    preset: str = "chen2019"
    design: list | None = None
    drop_rate: float | None = None
    frame_rate_hz: float = 120.0
    duration_s: float = 2.0
    start_noise: float = 1.0e-3
    hide_noise: bool = False


#: What ``--effect parameter:FIELD`` hides when no ``--param`` says: the field 10 % higher.
PARAMETER_DEFAULT_FACTOR = 1.1


def _parameter_hidden(experiment: str, name: str) -> OffLibraryEffect:
    """``parameter:FIELD`` as a hidden effect: a wrong nominal value of FIELD, given as
    ``value`` (the true value) or ``factor`` (true / nominal)."""
    field = fields_of(name)[0]
    want = {f.field for f in (P._TENSILE if experiment == "tensile" else P._DEPLOYMENT_ALL)}
    if len(fields_of(name)) != 1 or field not in want:
        raise ValueError(
            f"--effect {name!r}: a {experiment} parameter error is parameter:FIELD with FIELD "
            f"one of {', '.join(sorted(want))}"
        )
    return OffLibraryEffect(
        name,
        experiment,
        f"the nominal {field} is off",
        (
            Parameter("value", "", -1e300, 1e300, math.nan, f"the true {field}"),
            Parameter("factor", "1", 1e-6, 1e6, PARAMETER_DEFAULT_FACTOR, "true / nominal"),
        ),
    )


def _true_value(h: Hidden, cfg) -> tuple[str, float]:
    """The field of a hidden parameter error and its true value; ``h.values`` becomes
    ``{FIELD: value}``, the key the analysis reports it under."""
    field = fields_of(h.name)[0]
    nominal = float(getattr(cfg, field))
    v = h.values.get("value")
    value = float(v) if v is not None and math.isfinite(v) else nominal * h.values["factor"]
    h.values = {field: value}
    return field, value


def resolve_effects(experiment: str, names: list[str], params: dict[str, Any]) -> list[Hidden]:
    """Effect names (``none`` for none) and ``key=value`` parameters: ``key`` alone when only
    one hidden effect has it, else ``effect.key``. ``parameter:FIELD`` hides a wrong nominal
    parameter: ``--param value=V`` (the true value) or ``--param factor=F``."""
    names = [n for n in names if n != "none"]
    if len(set(names)) != len(names):
        raise ValueError(f"--effect: {names}: an effect is named twice")
    found: list[Effect | OffLibraryEffect] = []
    for n in names:
        eff = (
            _parameter_hidden(experiment, n)
            if is_parameter(n)
            else EFFECTS.get(n) or OFF_LIBRARY.get(n)
        )
        if eff is None:
            known = [e.name for e in EFFECTS.values() if e.experiment == experiment]
            off = [e.name for e in OFF_LIBRARY.values() if e.experiment == experiment]
            raise ValueError(
                f"--effect {n!r}: unknown; {experiment} effects: {', '.join(known)} "
                f"(outside the library, for tests: {', '.join(off)}) or none"
            )
        if eff.experiment != experiment:
            raise ValueError(f"--effect {n!r} belongs to the {eff.experiment} experiment")
        found.append(eff)
    values = {e.name: e.defaults() for e in found}
    for key, val in params.items():
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            raise ValueError(f"--param {key}={val!r}: must be a finite number")
        if "." in key:
            en, pn = key.split(".", 1)
            owners = [e for e in found if e.name == en and pn in e.parameter_names]
        else:
            pn = key
            owners = [e for e in found if pn in e.parameter_names]
        if not owners:
            allowed = [f"{e.name}.{p}" for e in found for p in e.parameter_names]
            raise ValueError(
                f"--param {key}: no hidden effect has this parameter; parameters: "
                f"{', '.join(allowed) or '(none: --effect none)'}"
            )
        if len(owners) > 1:
            raise ValueError(f"--param {key}: ambiguous; write effect.{pn}")
        eff = owners[0]
        par = next(p for p in eff.parameters if p.name == pn)
        if not par.lower <= val <= par.upper:
            raise ValueError(
                f"--param {key}={val!r}: outside [{par.lower:g}, {par.upper:g}] {par.unit}"
            )
        values[eff.name][pn] = float(val)
        if is_parameter(eff.name):  # one of value and factor: the one given wins
            values[eff.name]["factor" if pn == "value" else "value"] = math.nan
    return [
        Hidden(e.name, values[e.name], e.name in OFF_LIBRARY or is_parameter(e.name)) for e in found
    ]


def _drop(rng: np.random.Generator, n: int, rate: float) -> np.ndarray:
    keep = rng.random(n) >= rate
    keep[0] = keep[-1] = True
    return keep


# -- tensile -------------------------------------------------------------------------------------
def _tensile(spec: SynthSpec) -> tuple[pd.DataFrame, dict, dict]:
    from tethernet_gym.discrepancy.tensile_model import BandLaw, band_force  # noqa: PLC0415
    from tethernet_gym.tensile import TensileConfig  # noqa: PLC0415

    cfg = TensileConfig().replace(**spec.config)
    true_band = {}
    for h in spec.effects:
        if is_parameter(h.name):
            field, value = _true_value(h, cfg)
            true_band[field] = value
    try:
        true_cfg = cfg.replace(**true_band)
    except ValueError as exc:
        raise ValueError(f"--param: {exc}") from None
    ss = np.random.SeedSequence(spec.seed)
    rng_real, rng_noise, rng_drop = (np.random.default_rng(s) for s in ss.spawn(3))
    duration = (cfg.end_length - cfg.initial_length_m) / cfg.pull_speed_m_per_s
    n = int(math.floor(duration * cfg.sample_rate_hz)) + 1
    t = np.arange(n) / cfg.sample_rate_hz
    L = cfg.initial_length_m + cfg.pull_speed_m_per_s * t
    v = np.full(n, cfg.pull_speed_m_per_s)
    law: dict[str, Any] = {}
    realisation: dict[str, Any] = {}
    gain, offset, slack = 1.0, np.zeros(n), 0.0
    for h in spec.effects:
        p = h.values
        if h.name == "stitch_friction":
            law["friction_N"] = p["friction_N"]
        elif h.name == "stiffness_hardening":
            law["hardening"] = p["hardening"]
        elif h.name == "extra_damping":
            law["extra_Cs_Ns_per_m"] = p["extra_Cs_Ns_per_m"]
        elif h.name == "stitch_strength_scatter":
            z = rng_real.standard_normal(cfg.n_stitches)
            z -= z.mean()
            z /= np.sqrt(np.mean(z * z)) if cfg.n_stitches > 1 else 1.0
            f = np.clip(1.0 + p["break_scatter"] * z, 0.2, 2.0)
            law["break_factors"] = tuple(f)
            realisation["break_factors"] = f.tolist()
            p["break_scatter"] = scatter_of(f)  # the realised scatter (after any clipping)
        elif h.name == "sensor_gain":
            gain = 1.0 + p["gain"]
        elif h.name == "load_cell_offset":
            offset = offset + p["offset_N"]
        elif h.name == "load_cell_jump":
            offset = offset + np.where(t >= p["at_s"], p["jump_N"], 0.0)
        elif h.name == "stitch_stiffness_error":
            law["stitch_stiffness_factor"] = p["stiffness_factor"]
        elif h.name == "stick_slip":
            law["stick_slip_N"] = p["amplitude_N"]
            law["stick_slip_period_m"] = p["period_m"]
        elif h.name == "clamp_slip":
            slack = p["slack_m"]
    force = band_force(true_cfg, np.maximum(L - slack, 0.0), v, BandLaw(**law))[0]
    force = gain * force + offset + rng_noise.normal(0.0, spec.noise, n)
    keep = _drop(
        rng_drop, n, DEFAULTS["tensile"]["drop_rate"] if spec.drop_rate is None else spec.drop_rate
    )
    frame = pd.DataFrame({"time_s": t[keep], "elongation_m": L[keep], "force_N": force[keep]})
    sidecar = {
        "experiment": "tensile",
        "band": {
            k: getattr(cfg, k)
            for k in ("L0_m", "LN_m", "n_stitches", "a", "Ks_N_per_m", "Cs_Ns_per_m")
        },
        "pull_speed_m_per_s": cfg.pull_speed_m_per_s,
        "sample_rate_hz": cfg.sample_rate_hz,
    }
    return frame, sidecar, realisation


# -- deployment ----------------------------------------------------------------------------------
def _deployment(spec: SynthSpec) -> tuple[pd.DataFrame, dict, dict]:
    from tethernet_gym.presets import resolve_config  # noqa: PLC0415
    from tethernet_gym.simulation import simulate  # noqa: PLC0415

    nominal = resolve_config(spec.preset, spec.config)
    design = np.zeros(nominal.design_length) if spec.design is None else np.asarray(spec.design)
    ss = np.random.SeedSequence(spec.seed)
    s_fold, s_noise, s_drop = ss.spawn(3)
    fold_seed = int(s_fold.generate_state(1)[0])
    hidden: dict[str, Any] = {}
    delay, scale, tilt, jump = 0.0, 1.0, 0.0, None
    for h in spec.effects:
        p = h.values
        if h.name in EFFECTS:
            hidden.update(EFFECTS[h.name].overrides(p, nominal))
        elif is_parameter(h.name):
            field, value = _true_value(h, nominal)
            hidden[field] = value
        elif h.name == "launch_angle_error":
            hidden["launch_angle_deg"] = nominal.launch_angle_deg + p["angle_error_deg"]
        elif h.name == "pilot_mass_change":
            hidden["pilot_mass"] = nominal.pilot_mass * p["mass_factor"]
        elif h.name == "thread_stiffness_change":
            for k in ("thread_EA", "diagonal_EA", "riser_EA"):
                hidden[k] = getattr(nominal, k) * p["stiffness_factor"]
        elif h.name == "trigger_delay":
            delay = p["delay_s"]
        elif h.name == "camera_scale":
            scale = p["scale"]
        elif h.name == "camera_tilt":
            tilt = math.radians(p["tilt_deg"])
        elif h.name == "tracking_jump":
            jump = (int(round(p["pilot"])) - 1, p["jump_m"], p["at_s"])
    fps = spec.frame_rate_hz
    n = int(math.floor(spec.duration_s * fps + 1e-9)) + 1
    t = np.arange(n) / fps
    dt = nominal.dt
    every = max(1, int(round(1.0e-3 / dt)))
    t_max = spec.duration_s + max(delay, 0.0) + 4 * every * dt
    cfg = nominal.replace(
        **hidden,
        w_end=1e-9,
        t_max=t_max,
        snapshot_interval=every * dt,
        start_noise=spec.start_noise,
        seed=fold_seed,
    )
    run = simulate(design, cfg)
    from scipy.interpolate import CubicSpline  # noqa: PLC0415

    n_grid = min(run.snapshots.positions.shape[0], int(round(run.metrics["steps"] / every)) + 1)
    ts = np.arange(n_grid) * every * dt
    P = run.snapshots.positions[:n_grid][:, run.topology.pilots].reshape(n_grid, 12)
    true_t = np.clip(t + delay, 0.0, ts[-1])
    pos = CubicSpline(ts, P, axis=0)(true_t).reshape(n, 4, 3)
    if tilt:
        c, s = math.cos(tilt), math.sin(tilt)
        rot = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        pos = pos @ rot.T
    pos = scale * pos
    if jump is not None:
        q, size, at = jump
        pos[t >= at, q, 0] += size
    pos = pos + np.random.default_rng(s_noise).normal(0.0, spec.noise, pos.shape)
    rate = DEFAULTS["deployment"]["drop_rate"] if spec.drop_rate is None else spec.drop_rate
    keep = _drop(np.random.default_rng(s_drop), n, rate)
    frame = pd.DataFrame(pos[keep].reshape(-1, 12), columns=list(DEPLOYMENT_COLUMNS[1:]))
    frame.insert(0, "time_s", t[keep])
    sidecar = {
        "experiment": "deployment",
        "preset": spec.preset,
        "design": design.tolist(),
        "overrides": {k: list(v) if isinstance(v, tuple) else v for k, v in spec.config.items()},
        "frame_rate_hz": fps,
    }
    realisation = {
        "start_noise": spec.start_noise,
        "fold_seed": fold_seed,
        "hidden_overrides": {k: list(v) if isinstance(v, tuple) else v for k, v in hidden.items()},
    }
    return frame, sidecar, realisation


def synthesize(spec: SynthSpec, out: str | Path) -> dict:
    """Write ``out`` (CSV), its sidecar and ``*.truth.json``; return the truth."""
    out = Path(out)
    if out.suffix != ".csv":
        raise ValueError(f"--out {out}: must end in .csv (the sidecar is written beside it)")
    if not (spec.noise >= 0 and math.isfinite(spec.noise)):
        raise ValueError(f"--noise {spec.noise!r}: must be a finite number >= 0")
    if spec.experiment == "tensile":
        frame, sidecar, realisation = _tensile(spec)
        noise_key = "force_N"
    elif spec.experiment == "deployment":
        frame, sidecar, realisation = _deployment(spec)
        noise_key = "position_m"
    else:
        raise ValueError(f"--experiment {spec.experiment!r}: must be tensile or deployment")
    if not spec.hide_noise and spec.noise > 0:
        sidecar["noise_std"] = {noise_key: spec.noise}
    truth = {
        "experiment": spec.experiment,
        "effects": [h.name for h in spec.effects],
        "named_effect": spec.effects[0].name if spec.effects else "none",
        "off_library": any(h.off_library for h in spec.effects),
        "parameters": {h.name: h.values for h in spec.effects},
        "noise": spec.noise,
        "noise_in_sidecar": not spec.hide_noise and spec.noise > 0,
        "seed": spec.seed,
        "nominal_overrides": sidecar.get("overrides", spec.config),
        "realisation": realisation,
    }
    write_csv_atomic(frame, out)
    write_json_atomic(out.with_suffix(".json"), sidecar)
    write_json_atomic(out.with_suffix(".truth.json"), truth)
    return truth
