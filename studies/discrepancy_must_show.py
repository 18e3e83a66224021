"""Issue 17's must-show numbers from the evaluation's case rows (README.md's first table)."""

from __future__ import annotations

import math

import pandas as pd


def ambiguous_right(g: pd.DataFrame) -> pd.Series:
    """Cases reported "unexplained" because the hidden parameter's correction (its field, or
    a group holding it) fits as well as a measurement artefact (artefacts.py)."""
    if "ambiguous_correction" not in g.columns:
        return pd.Series(False, index=g.index)

    def holds(row) -> bool:
        field = row.hidden.split(":", 1)[1]
        names = str(row.ambiguous_correction or "").split(";")
        return row.named_effect == "unexplained" and any(
            n.startswith("parameter:") and field in n.split(":", 1)[1].split("+") for n in names
        )

    return g.apply(holds, axis=1).astype(bool)


def unused_fields() -> set[str]:
    """Deployment fields the chen2019 preset does not use: ``net_mass`` when all three line
    densities are given (the net's mass is then their sum), so an error of it changes no
    data and "none" is the right answer (docs/discrepancy.md, section 7)."""
    from tethernet_gym.lines import uses_net_mass  # noqa: PLC0415
    from tethernet_gym.presets import resolve_config  # noqa: PLC0415

    return set() if uses_net_mass(resolve_config("chen2019", {})) else {"net_mass"}


def must_show(df: pd.DataFrame, meta: dict) -> list[tuple[str, str, bool]]:
    """Issue 17's must-show numbers: (criterion, value, passed)."""
    out = []

    def add(label, num, den, bar):
        frac = num / den if den else math.nan
        out.append((label, f"{frac:.1%} ({num} of {den}; bar {bar:.0%})", bool(frac >= bar)))

    lib = df[df.group == "library"]
    right = lib.named_effect == lib.hidden
    add("library effect named", int(right.sum()), len(lib), 0.95)
    add("... and its parameters within 20 %", int((right & (lib.max_parameter_error <= 0.2)).sum()),
        len(lib), 0.95)  # fmt: skip
    every = df[df.group == "parameter"]
    unused = every.hidden.map(lambda h: h.split(":", 1)[1]).isin(unused_fields())
    par = every[~unused]
    named = par.parameter_named.astype(bool)
    strict = named & (par.named_effect != "unexplained")
    amb = named & ambiguous_right(par)
    ok = par.value_error <= 0.1
    add("parameter error: right field or group, value within 10 %", int((strict & ok).sum()),
        len(par), 0.90)  # fmt: skip
    add("... counting an ambiguity that lists it (with its value) as right",
        int(((strict | amb) & ok).sum()), len(par), 0.90)  # fmt: skip
    if unused.any():
        fields = ", ".join(sorted(set(every.hidden[unused])))
        out.append((f"(left out: {int(unused.sum())} cases of {fields}, a field the nominal "
                    "configuration does not use)", "-", True))  # fmt: skip
    null = df[df.group == "null"]
    add('null "none"', int((null.named_effect == "none").sum()), len(null), 0.95)
    off = df[df.group == "off_tier"]
    unexpl = off.named_effect == "unexplained"
    add('outside both tiers "unexplained"', int(unexpl.sum()), len(off), 0.90)
    wrong = ~off.named_effect.isin(["unexplained", "none"]) & (
        off.rms_after <= 1.3 * off.noise_floor
    )
    out.append(("... confident wrong name with rms_after <= 1.3 noise floor",
                f"{int(wrong.sum())} cases (bar 0)", bool(wrong.sum() == 0)))  # fmt: skip
    add("... localised (right channel and window), of those unexplained",
        int((off.localised.astype(bool) & unexpl).sum()), int(unexpl.sum()), 0.80)  # fmt: skip
    for sc in meta.get("single_calls", []):
        out.append((f"one deployment call ({sc['case']})",
                    f"{sc['wall_time_s']:.1f} s at load {sc.get('load', math.nan):.1f} (bar 60 s)",
                    bool(sc["wall_time_s"] <= 60.0)))  # fmt: skip
    return out
