"""``model.json``: the corrected model, usable by ``tethernet simulate --model``, ``tethernet
tensile --model`` and from Python.

    >>> from tethernet_gym.discrepancy.model import load_model
    >>> m = load_model("out/model.json")                      # doctest: +SKIP
    >>> run = m.simulate()  # deployment: the design and overrides it holds  # doctest: +SKIP
    >>> curve = m.tensile().curve  # tensile: the band law with its effects  # doctest: +SKIP

A deployment model is a preset, a design and ``overrides`` (the sidecar's nominal overrides
merged with the effects', e.g. ``air_density`` or ``gravity_vector``): ``tethernet simulate``
runs it with no code of this package. A tensile model is a band (the TensileConfig fields) and
the fitted band-law effects (friction, hardening, break factors, extra damping), which this
package's band law evaluates.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tethernet_gym.discrepancy.errors import ModelFileError
from tethernet_gym.discrepancy.spec import ModelSpec

FORMAT = "tethernet-model"
VERSION = 1


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return list(v)
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


@dataclass
class CorrectedModel:
    experiment: str
    spec: ModelSpec
    preset: str | None = None
    design: list | None = None
    nominal_overrides: dict = field(default_factory=dict)
    tensile_config: dict = field(default_factory=dict)
    source: dict = field(default_factory=dict)

    # -- deployment ------------------------------------------------------------------------------
    def overrides(self) -> dict:
        """NetConfig overrides of the corrected deployment model (nominal ones included)."""
        from tethernet_gym.presets import resolve_config  # noqa: PLC0415

        self._need("deployment")
        cfg = resolve_config(self.preset, self.nominal_overrides)
        return {**self.nominal_overrides, **self.spec.overrides(cfg)}

    def simulate(self, design=None, **overrides):
        """Deploy the corrected model (``overrides`` on top of the model's own)."""
        import numpy as np  # noqa: PLC0415

        from tethernet_gym.simulation import simulate  # noqa: PLC0415

        self._need("deployment")
        x = np.asarray(self.design if design is None else design, dtype=float)
        return simulate(x, self.preset, **{**self.overrides(), **overrides})

    # -- tensile ---------------------------------------------------------------------------------
    def config(self, **overrides):
        from tethernet_gym.tensile import TensileConfig  # noqa: PLC0415

        self._need("tensile")
        return TensileConfig().replace(**{**self.tensile_config, **overrides})

    def band_law(self):
        from tethernet_gym.discrepancy.tensile_model import BandLaw  # noqa: PLC0415

        self._need("tensile")
        return BandLaw(**self.spec.law_kwargs())

    def tensile(self, cfg=None, **overrides):
        """The tensile test with the corrected band law, as a ``TensileResult``."""
        from tethernet_gym.discrepancy.tensile_model import tensile_curve  # noqa: PLC0415
        from tethernet_gym.tensile import TensileResult  # noqa: PLC0415

        cfg = cfg or self.config(**overrides)
        law = self.band_law()
        n_law = len(law.break_factors) if law.break_factors is not None else cfg.n_stitches
        if n_law != cfg.n_stitches:
            raise ModelFileError(
                f"n_stitches={cfg.n_stitches}: the model's stitch_strength_scatter holds "
                f"{n_law} break factors, one per stitch of the band it was fitted to"
            )
        return TensileResult(cfg, tensile_curve(cfg, law))

    def _need(self, experiment: str) -> None:
        if self.experiment != experiment:
            raise ModelFileError(
                f"model.json: experiment={self.experiment!r}: this is a {self.experiment} "
                f"model, not a {experiment} one"
            )

    # -- the file --------------------------------------------------------------------------------
    def to_json(self) -> dict:
        out: dict[str, Any] = {"format": FORMAT, "version": VERSION, "experiment": self.experiment}
        effects = self.spec.to_json()
        if self.experiment == "deployment":
            from tethernet_gym.presets import resolve_config  # noqa: PLC0415

            cfg = resolve_config(self.preset, self.nominal_overrides)
            for item, term in zip(effects, self.spec.terms, strict=True):
                item["overrides"] = _plain(term.effect.overrides(term.values, cfg))
            out |= {
                "preset": self.preset,
                "design": list(self.design),
                "nominal_overrides": _plain(self.nominal_overrides),
                "effects": effects,
                "overrides": _plain(self.overrides()),
            }
        else:
            out |= {
                "config": dict(self.tensile_config),
                "effects": effects,
                "band_law": _plain(self.spec.law_kwargs()),
            }
        out["source"] = self.source
        return out

    def save(self, path: str | Path) -> Path:
        from tethernet_gym.io import write_json_atomic  # noqa: PLC0415

        return write_json_atomic(path, self.to_json())


def from_payload(payload: dict, where: str = "model.json") -> CorrectedModel:
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ModelFileError(f"{where}: not a tethernet model file (format={FORMAT!r} missing)")
    if payload.get("version") != VERSION:
        raise ModelFileError(
            f"{where}: version={payload.get('version')!r}: this tethernet reads version {VERSION}"
        )
    experiment = payload.get("experiment")
    if experiment not in ("tensile", "deployment"):
        raise ModelFileError(f"{where}: experiment={experiment!r}: must be tensile or deployment")
    try:
        spec = ModelSpec.from_json(payload.get("effects") or [], experiment)
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{where}: effects: {exc}") from None
    if experiment == "deployment":
        return CorrectedModel(
            experiment,
            spec,
            preset=payload.get("preset", "chen2019"),
            design=list(payload.get("design") or []),
            nominal_overrides=dict(payload.get("nominal_overrides") or {}),
            source=dict(payload.get("source") or {}),
        )
    return CorrectedModel(
        experiment,
        spec,
        tensile_config=dict(payload.get("config") or {}),
        source=dict(payload.get("source") or {}),
    )


def load_model(path: str | Path) -> CorrectedModel:
    """Read a ``model.json`` written by ``tethernet discrepancy --out``."""
    path = Path(path)
    try:
        payload = json.loads(path.read_text())
    except FileNotFoundError:
        raise ModelFileError(f"{path}: no such model file") from None
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    return from_payload(payload, str(path))


def from_result(result) -> CorrectedModel:
    """The corrected model of a :class:`~tethernet_gym.discrepancy.workflow.Result`."""
    data = result.data
    js = result.summary()
    source = {
        "data": str(data.path),
        "named_effect": js["named_effect"],
        "rms_before": js["rms_before"],
        "rms_after": js["rms_after"],
        "noise_floor": js["noise_floor"],
    }
    spec = result.selection.spec
    if data.experiment == "deployment":
        return CorrectedModel(
            "deployment",
            spec,
            preset=data.preset,
            design=[float(v) for v in data.design],
            nominal_overrides=dict(data.overrides),
            source=source,
        )
    cfg = data.config
    keys = (
        "L0_m",
        "LN_m",
        "n_stitches",
        "a",
        "Ks_N_per_m",
        "Cs_Ns_per_m",
        "pull_speed_m_per_s",
        "sample_rate_hz",
    )
    return CorrectedModel(
        "tensile", spec, tensile_config={k: getattr(cfg, k) for k in keys}, source=source
    )
