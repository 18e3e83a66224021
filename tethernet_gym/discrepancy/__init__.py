"""The model-discrepancy workflow: where simulation and measurement disagree, which missing
effect explains it, and the corrected model (INTERFACES.md "Discrepancy workflow").

    >>> from tethernet_gym.discrepancy import analyse, EFFECTS
    >>> sorted(EFFECTS)[:2]
    ['aero_drag', 'extra_damping']

One concept per module: ``data`` (CSV and sidecar in, validated), ``noise`` (the noise floor),
``residuals`` (RMS, disagreement windows, Ljung-Box), ``tensile_model`` (the band law with
effects, vectorised), ``effects`` (the candidate library), ``tensile_problem`` and
``deployment_problem`` (each experiment as a fitting problem), ``fitting`` (bounded least
squares, BIC), ``selection`` (stepwise, the verdict), ``synth`` and ``offlibrary``
(synthetic data with hidden effects), ``model`` (model.json), ``report`` (report.md and
figures), ``workflow`` (all of it for one data set).
"""

from tethernet_gym.discrepancy.effects import EFFECTS, effects_for, get_effect
from tethernet_gym.discrepancy.errors import DataError, ModelFileError
from tethernet_gym.discrepancy.workflow import Result, analyse

__all__ = [
    "EFFECTS",
    "DataError",
    "ModelFileError",
    "Result",
    "analyse",
    "effects_for",
    "get_effect",
]
