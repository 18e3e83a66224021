"""The cases of the discrepancy evaluation and one case run: synth, then the workflow.

Groups (seeds 1..; the calibration uses seeds from 10001, which the evaluation never uses):
  library         each canonical effect at two magnitudes and two noise levels
  null            no hidden effect
  parameter       a wrong nominal parameter (PARAMETER_ERRORS), two sizes, two noise levels
  parameter_pair  a parameter error and a library effect at once
  off_tier        effects outside both tiers (OFF_TIER), with where they live
  pair            two library effects at once
Half the seeds (the odd ones) leave noise_std out of the sidecar, so the noise floor is
estimated from the data. ``size``: "full" (the committed evaluation), "reduced" (a few seeds
per cell: evidence on a busy machine) or "quick" (one case per cell, a smoke test).
"""

from __future__ import annotations

import math
import resource
import time
from pathlib import Path
from typing import Any

import numpy as np

NOISE = {"tensile": (0.05, 0.2), "deployment": (0.005, 0.02)}
MAGNITUDES: dict[str, Any] = {
    "stitch_friction": ({"friction_N": 0.5}, {"friction_N": 2.0}),
    "stiffness_hardening": ({"hardening": 0.1}, {"hardening": 0.4}),
    "stitch_strength_scatter": ({"break_scatter": 0.03}, {"break_scatter": 0.1}),
    "extra_damping": ({"extra_Cs_Ns_per_m": 20.0}, {"extra_Cs_Ns_per_m": 80.0}),
    "aero_drag": ({"air_density_kg_per_m3": 0.4}, {"air_density_kg_per_m3": 1.2}),
    "gravity": (1.0, 9.81),  # |g| in m/s^2, direction drawn per seed
    "launch_speed_loss": ({"speed_loss_m_per_s": 0.5}, {"speed_loss_m_per_s": 2.0}),
}
EXPERIMENT = {
    "stitch_friction": "tensile",
    "stiffness_hardening": "tensile",
    "stitch_strength_scatter": "tensile",
    "extra_damping": "tensile",
    "aero_drag": "deployment",
    "gravity": "deployment",
    "launch_speed_loss": "deployment",
}
#: Outside both tiers, with where the disagreement truly lives (for the localisation check):
#: the channels it may lead with ("" any) and its window (start, end) in seconds, None for
#: the record's end. A load-cell gain error and a stitch stiffness error are no longer here:
#: they are parameter errors of the tensile test (the rig's ``load_cell_gain``, the band's
#: ``Ks_N_per_m``: one group to a one-speed test), as pilot mass and launch angle errors are
#: parameter errors of the deployment.
OFF_TIER: dict[str, Any] = {
    "tensile": {
        "load_cell_offset": ({"offset_N": 0.3}, ("force_N",), (0.0, None)),
        "load_cell_jump": ({"jump_N": 0.5, "at_s": 12.0}, ("force_N",), (12.0, None)),
        "stick_slip": ({"amplitude_N": 1.0, "period_m": 2e-3}, ("force_N",), (1.3, 22.7)),
        "clamp_slip": ({"slack_m": 2e-3}, ("force_N",), (1.7, 23.1)),
    },
    "deployment": {
        "trigger_delay": ({"delay_s": 0.01}, ("",), (0.0, None)),
        "camera_scale": ({"scale": 1.03}, ("",), (0.0, None)),
        "camera_tilt": ({"tilt_deg": 3.0}, ("_y_", "_z_"), (0.0, None)),
        "tracking_jump": ({"jump_m": 0.05, "at_s": 0.6, "pilot": 2.0}, ("p2_x_m",), (0.6, None)),
    },
}
#: Parameter errors: (field, true/nominal factors or true values) by experiment. Cs_Ns_per_m
#: is left out: at the test's 5 mm/s, Cs v is 5 mN per stitch, below any noise tested.
PARAMETER_ERRORS: dict[str, Any] = {
    "tensile": (
        ("Ks_N_per_m", {"factor": 0.9}, {"factor": 1.15}),
        ("a", {"factor": 0.8}, {"factor": 1.2}),
        ("L0_m", {"factor": 0.7}, {"factor": 1.3}),
        ("LN_m", {"factor": 0.95}, {"factor": 1.05}),
        ("load_cell_gain", {"factor": 0.95}, {"factor": 1.08}),
    ),
    "deployment": (
        ("pilot_mass", {"factor": 0.8}, {"factor": 1.2}),
        ("launch_angle_deg", {"value": 42.0}, {"value": 48.0}),
        ("launch_speed", {"factor": 1.05}, {"factor": 1.1}),
        ("net_mass", {"factor": 0.7}, {"factor": 1.4}),
    ),
}
#: A parameter error and a library effect at once.
#: Ks is, to a one-speed tensile test, the same data as the load cell's gain (named as the
#: group of the two); LN_m moves the force drops, which no artefact does.
PARAMETER_PAIRS: tuple[Any, ...] = (
    ("tensile", ("Ks_N_per_m", {"factor": 1.15}), ("stitch_friction", {"friction_N": 1.0})),
    ("tensile", ("LN_m", {"factor": 0.95}), ("stitch_friction", {"friction_N": 1.0})),
    ("deployment", ("pilot_mass", {"factor": 0.8}), ("gravity", 9.81)),
)
PAIRS = (
    ("stitch_friction", "stiffness_hardening"),
    ("extra_damping", "stitch_strength_scatter"),
    ("aero_drag", "gravity"),
    ("launch_speed_loss", "gravity"),
)
CALIBRATION_SEED = 10001


def _gravity(magnitude: float, seed: int) -> dict:
    """A direction across oz, as a ground test's camera frame would have it, tilted at most
    30 degrees towards +-z: drawn per seed."""
    rng = np.random.default_rng(1000 + seed)
    az = rng.uniform(0, 2 * np.pi)
    el = rng.uniform(-np.pi / 6, np.pi / 6)
    v = magnitude * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return {"g_x_m_per_s2": float(v[0]), "g_y_m_per_s2": float(v[1]), "g_z_m_per_s2": float(v[2])}


def _params(effect: str, level: int, seed: int) -> dict:
    mag = MAGNITUDES[effect][level]
    return _gravity(mag, seed) if effect == "gravity" else dict(mag)


#: Seeds per cell, by size and experiment. "reduced" is the evidence a busy shared machine
#: affords: the deployment's library and null cells (the first tier's code, unchanged by the
#: parameter tier, which runs only when it fails) get one seed at the lower noise.
_FULL = {"library": 5, "null": 20, "parameter": 5, "off_tier": 5, "pair": 10, "ppair": 10}
SEEDS: dict[str, Any] = {
    "full": {"tensile": _FULL, "deployment": _FULL},
    "reduced": {
        "tensile": {"library": 1, "null": 3, "parameter": 2, "off_tier": 2, "pair": 1, "ppair": 2},
        "deployment": {
            "library": 1,
            "null": 1,
            "parameter": 1,
            "off_tier": 1,
            "pair": 0,
            "ppair": 1,
            "noise_levels": 1,
        },
    },
    "quick": {
        "tensile": dict.fromkeys(_FULL, 1),
        "deployment": dict.fromkeys(_FULL, 1),
    },
}
CALIBRATION_CASES = {"full": (20, 40), "reduced": (10, 3), "quick": (2, 2)}


def _case(group, experiment, effects, params, noise, seed, tag) -> dict:
    return {
        "id": f"{group}-{experiment}-{tag}-n{noise:g}-s{seed}",
        "group": group,
        "experiment": experiment,
        "effects": effects,
        "params": params,
        "noise": noise,
        "seed": seed,
        "hide_noise": seed % 2 == 1,
    }


def calibration_cases(size: str = "full") -> list[dict]:
    """Null data only, seeds from CALIBRATION_SEED (tensile, deployment counts per noise)."""
    out = []
    for exp, n_cal in zip(("tensile", "deployment"), CALIBRATION_CASES[size], strict=True):
        for noise in NOISE[exp]:
            for s in range(CALIBRATION_SEED, CALIBRATION_SEED + n_cal):
                out.append(_case("null", exp, [], {}, noise, s, "none"))
    return out


def cases(size: str = "full") -> list[dict]:
    out = []

    def seeds(exp, group):
        return SEEDS[size][exp].get(group, 0)

    def noises(exp):
        return NOISE[exp][: SEEDS[size][exp].get("noise_levels", 2)]

    for eff, exp in EXPERIMENT.items():
        for level in (0, 1):
            for noise in noises(exp):
                for s in range(1, 1 + seeds(exp, "library")):
                    seed = s + 10 * level + (100 if noise == NOISE[exp][1] else 0)
                    par = {eff: _params(eff, level, seed)}
                    out.append(_case("library", exp, [eff], par, noise, seed, f"{eff}-m{level}"))
    for exp in ("tensile", "deployment"):
        for noise in noises(exp):
            for s in range(1, 1 + seeds(exp, "null")):
                out.append(_case("null", exp, [], {}, noise, 200 + s, "none"))
        for eff, (par, _, _) in OFF_TIER[exp].items():
            for s in range(1, 1 + seeds(exp, "off_tier")):
                noise = NOISE[exp][s % 2]
                out.append(_case("off_tier", exp, [eff], {eff: dict(par)}, noise, 300 + s, eff))
        for field, *sizes in PARAMETER_ERRORS[exp]:
            name = f"parameter:{field}"
            for level, par in enumerate(sizes):
                for s in range(1, 1 + seeds(exp, "parameter")):
                    noise = NOISE[exp][(s + level) % 2]
                    seed = 500 + s + 10 * level
                    tag = f"{field}-m{level}"
                    out.append(_case("parameter", exp, [name], {name: par}, noise, seed, tag))
    for a, b in PAIRS:
        exp = EXPERIMENT[a]
        for s in range(1, 1 + seeds(exp, "pair")):
            seed = 400 + s
            par = {a: _params(a, 1, seed), b: _params(b, 1, seed)}
            out.append(_case("pair", exp, [a, b], par, NOISE[exp][s % 2], seed, f"{a}+{b}"))
    for exp, (field, ppar), (eff, epar) in PARAMETER_PAIRS:
        name = f"parameter:{field}"
        for s in range(1, 1 + seeds(exp, "ppair")):
            seed = 600 + s
            e_par = _gravity(epar, seed) if eff == "gravity" else dict(epar)
            par = {name: dict(ppar), eff: e_par}
            tag = f"{field}+{eff}"
            out.append(_case("parameter_pair", exp, [name, eff], par, NOISE[exp][s % 2], seed, tag))
    return out


# -- one case ----------------------------------------------------------------------------------
def _relative_error(fit: dict[str, Any], truth: dict[str, Any]) -> float:
    keys = sorted(truth)
    t = np.array([truth[k] for k in keys])
    f = np.array([fit.get(k, np.nan) for k in keys])
    return float(np.linalg.norm(f - t)) / max(float(np.linalg.norm(t)), 1e-300)


def _parameter_result(js: dict, name: str, truth_value: float, nominal: float) -> dict:
    """Named right (the field, or a group holding it) and the errors of its value."""
    field = name.split(":", 1)[1]
    found = [
        n
        for n in js["effects"]
        if n.startswith("parameter:") and field in n.split(":", 1)[1].split("+")
    ]
    if not found:
        return {"parameter_named": False, "value_error": math.nan, "change_error": math.nan}
    v = js["parameters"][found[0]][field]
    change = truth_value - nominal
    return {
        "parameter_named": True,
        "parameter_grouped": "+" in found[0],
        "value_error": abs(v - truth_value) / abs(truth_value),
        "change_error": abs(v - truth_value) / abs(change) if change else math.nan,
    }


def _localisation_right(block: dict | None, experiment: str, effect: str, end: float) -> bool:
    if not block:
        return False
    _, channels, (a, b) = OFF_TIER[experiment][effect]
    b = end if b is None else b
    lead = block["channels"][0]
    ok_channel = any(c in lead for c in channels) if channels != ("",) else True
    if channels == ("p2_x_m",):
        ok_channel = lead == "p2_x_m"
    s, e = block["window"]["start"], block["window"]["end"]
    overlap = max(0.0, min(e, b) - max(s, a))
    ok_window = overlap >= 0.5 * max(e - s, 1e-9)
    return bool(ok_channel and ok_window)


def run_case(case: dict, workdir: str, *, screen_parameters: bool = False) -> dict:
    from tethernet_gym.discrepancy import analyse  # noqa: PLC0415
    from tethernet_gym.discrepancy.synth import SynthSpec, resolve_effects, synthesize  # noqa

    exp = case["experiment"]
    params = {f"{e}.{k}": v for e, p in case["params"].items() for k, v in p.items()}
    hidden = resolve_effects(exp, case["effects"], params)
    spec = SynthSpec(exp, hidden, case["noise"], case["seed"], hide_noise=case["hide_noise"])
    path = Path(workdir) / f"{case['id'].replace(':', '_')}.csv"
    truth = synthesize(spec, path)
    tic, cpu = time.perf_counter(), _cpu()
    result: Any = analyse(path, screen_parameters=screen_parameters)
    js = result.summary()
    wall, cpu = time.perf_counter() - tic, _cpu() - cpu
    end = float(result.data.time_s[-1])
    for suffix in (".csv", ".json", ".truth.json"):
        path.with_suffix(suffix).unlink(missing_ok=True)
    row = {k: case[k] for k in ("id", "group", "experiment", "noise", "seed", "hide_noise")}
    lib = [c for c in js["candidates"] if not c["effect"].startswith("parameter:")]
    par = js["parameter_candidates"]
    u = js["unexplained"]
    row |= {
        "hidden": "+".join(case["effects"]) or "none",
        "named_effect": js["named_effect"],
        "effects_found": "+".join(js["effects"]) or "none",
        "tier": js["tier"],
        "rms_before": js["rms_before"],
        "rms_after": js["rms_after"],
        "noise_floor": js["noise_floor"],
        "sigma": js["measurement_noise"]["sigma"],
        "sigma_source": js["measurement_noise"]["source"],
        "z_after": js["check_after"]["z"],
        "windows_after": js["check_after"]["windows"],
        "z_holdout": (js["check_after"]["holdout"] or {}).get("z", math.nan),
        "windows_holdout": (js["check_after"]["holdout"] or {}).get("windows", 0),
        "min_delta_bic": min(c["delta_bic"] for c in lib),
        "min_delta_bic_parameter": min((c["delta_bic"] for c in par), default=math.nan),
        "best_candidate": min(js["candidates"], key=lambda c: c["delta_bic"])["effect"],
        "groups": ";".join(g["group"] for g in js["identifiability"]),
        "ambiguous_with": ";".join(
            "+".join(r["name"] for r in a["rivals"]) for a in js.get("ambiguity", [])
        ),
        "ambiguous_correction": ";".join(a["correction"] for a in js.get("ambiguity", [])),
        "loc_channels": "" if u is None else ",".join(u["channels"]),
        "loc_start": math.nan if u is None else u["window"]["start"],
        "loc_end": math.nan if u is None else u["window"]["end"],
        "loc_shape": "" if u is None else u["shape"],
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "truth_parameters": truth["parameters"],
        "fitted_parameters": js["parameters"],
    }
    errs = {}
    for eff, tp in truth["parameters"].items():
        if eff.startswith("parameter:"):
            field = eff.split(":", 1)[1]
            nominal = _nominal(exp, field, truth)
            row |= _parameter_result(js, eff, tp[field], nominal)
            row["parameter_true"], row["parameter_nominal"] = tp[field], nominal
        elif eff in js["parameters"]:
            errs[eff] = _relative_error(js["parameters"][eff], tp)
    row["parameter_errors"] = errs
    lib_truth = [e for e in truth["parameters"] if not e.startswith("parameter:")]
    row["max_parameter_error"] = (
        max(errs.values()) if errs and len(errs) == len(lib_truth) else math.nan
    )
    if case["group"] == "off_tier":
        row["localised"] = _localisation_right(u, exp, case["effects"][0], end)
    return row


def _cpu() -> float:
    """CPU seconds of this process, every thread (the machine is shared: wall time says
    more about the load than about the workflow)."""
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def _nominal(experiment: str, field: str, truth: dict) -> float:
    if experiment == "tensile":
        from tethernet_gym.tensile import TensileConfig  # noqa: PLC0415

        return float(getattr(TensileConfig(), field))
    from tethernet_gym.presets import resolve_config  # noqa: PLC0415

    return float(getattr(resolve_config("chen2019", truth["nominal_overrides"]), field))
