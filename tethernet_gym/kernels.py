"""The numba kernels' public face: the compiled entry points and the arrays' layout.

Three compiled entry points, kept few because a clean clone compiles them once (``cache=True``):

``run_deployment``  one deployment, the whole time loop compiled (:mod:`.kernels_deploy`);
``run_batch``       many deployments of one net in parallel (``prange``), each by calling
                    ``run_deployment``, so a design gives the same bits alone or in a batch;
``band_force_series`` a band pulled along a prescribed length history (the tensile test,
                    :mod:`.kernels_tensile`), through the same stitch law as the net.

The force laws are in :mod:`.kernels_forces`, what is measured on the state (areas,
distances, the field, energies) in :mod:`.kernels_geometry`, and the index layout of the
parameter, sample and summary arrays in :mod:`.kernels_layout` (re-exported here).
"""

from tethernet_gym.kernels_deploy import run_batch, run_deployment
from tethernet_gym.kernels_geometry import expanded_area
from tethernet_gym.kernels_layout import *  # noqa: F403
from tethernet_gym.kernels_tensile import band_force_series

#: The shoelace area of the pilots' polygon, under the name the tests have used.
_expanded_area = expanded_area

__all__ = ["band_force_series", "expanded_area", "run_batch", "run_deployment"]
