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

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tethernet_gym.discrepancy.errors import ModelFileError
from tethernet_gym.discrepancy.limits import check_work, read_json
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
    path: str = "model.json"  # where it was read from, for messages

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
        corrected = {**self.tensile_config, **self.spec.config_overrides(), **overrides}
        return TensileConfig().replace(**corrected)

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
                f"{self.path}: experiment={self.experiment!r}: this is a {self.experiment} "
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
                "corrected_config": self.config().__dict__ | {},
                "effects": effects,
                "band_law": _plain(self.spec.law_kwargs()),
            }
        out["source"] = self.source
        return out

    def save(self, path: str | Path) -> Path:
        from tethernet_gym.io import write_json_atomic  # noqa: PLC0415

        return write_json_atomic(path, self.to_json())


def from_payload(payload: dict, where: str = "model.json") -> CorrectedModel:
    """A model from a parsed model.json; every field checked, errors naming ``where`` and the
    field (a ``ModelFileError``, exit status 2 on the command line)."""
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
    source = _object(payload, "source", where)
    if experiment == "deployment":
        return _deployment_model(payload, spec, source, where)
    config = _object(payload, "config", where)
    model = CorrectedModel(experiment, spec, tensile_config=config, source=source, path=where)
    try:
        model.config()
    except ValueError as exc:
        raise ModelFileError(f"{where}: config: {exc}") from None
    return model


def _object(payload: dict, key: str, where: str) -> dict:
    value = payload.get(key) or {}
    if not isinstance(value, dict):
        raise ModelFileError(f"{where}: {key}: must be an object, got {type(value).__name__}")
    return dict(value)


def _deployment_model(payload: dict, spec: ModelSpec, source: dict, where: str):
    from tethernet_gym.presets import resolve_config  # noqa: PLC0415
    from tethernet_gym.simulation import validate_design  # noqa: PLC0415

    preset = payload.get("preset", "chen2019")
    if not isinstance(preset, str) or not preset:
        raise ModelFileError(f"{where}: preset={preset!r}: must be a preset name")
    nominal = _object(payload, "nominal_overrides", where)
    nominal = {k: tuple(v) if isinstance(v, list) else v for k, v in nominal.items()}
    design = payload.get("design")
    if not isinstance(design, list) or any(
        isinstance(v, bool) or not isinstance(v, (int, float)) for v in design
    ):
        raise ModelFileError(f"{where}: design={design!r}: must be a list of numbers")
    model = CorrectedModel(
        "deployment",
        spec,
        preset=preset,
        design=list(design),
        nominal_overrides=nominal,
        source=source,
        path=where,
    )
    try:
        cfg = resolve_config(preset, model.overrides())
        validate_design(design, cfg)
        check_work(cfg)
    except ValueError as exc:
        raise ModelFileError(f"{where}: {exc}") from None
    return model


def load_model(path: str | Path) -> CorrectedModel:
    """Read a ``model.json`` written by ``tethernet discrepancy --out``."""
    path = Path(path)
    payload = read_json(path, ModelFileError, "model file")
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
        "load_cell_gain",
    )
    return CorrectedModel(
        "tensile", spec, tensile_config={k: getattr(cfg, k) for k in keys}, source=source
    )
