"""The model-discrepancy workflow: where simulation and measurement disagree, which missing
effect explains it, and the corrected model (docs/interfaces.md "Discrepancy workflow").

    >>> from tethernet_gym.discrepancy import analyse, EFFECTS
    >>> sorted(EFFECTS)[:2]
    ['aero_drag', 'extra_damping']

One concept per module: ``data`` (CSV and sidecar in: ``data_format`` shared, ``tensile_data``
and ``deployment_data`` per experiment), ``limits`` (bounded inputs: JSON read safely, work
limits, long records thinned), ``noise`` (the noise floor), ``residuals`` (RMS, disagreement
windows, Ljung-Box), ``tensile_model`` (the band law with effects, vectorised), ``effects``
(the candidate library), ``parameters`` (the second tier: nominal parameters as candidates),
``tensile_problem`` and ``deployment_problem`` (each experiment as a fitting problem),
``fitting`` (bounded least squares, BIC), ``ensemble_fit`` (the deployment's ensemble
Gauss-Newton), ``selection`` (stepwise over both tiers, the verdict), ``identifiability``
(parameters the data cannot tell apart, profiles), ``localisation`` (where an unexplained
disagreement lives), ``synth`` and ``offlibrary`` (synthetic data with hidden effects),
``spec`` (a model variant), ``model`` (model.json), ``report`` and ``report_figures``
(report.md and figures), ``workflow`` (all of it for one data set).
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
