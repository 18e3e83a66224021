"""The numba kernels' public face: the compiled entry points and the arrays' layout.

Three compiled entry points, kept few because a clean clone compiles them once (``cache=True``):

``run_deployment``  one deployment, the whole time loop compiled (:mod:`.kernels_deploy`);
``run_batch``       many deployments of one net in parallel (``prange``), each by calling
                    ``run_deployment``, so a design gives the same bits alone or in a batch;
``band_force_series`` a band pulled along a prescribed length history (the tensile test,
                    :mod:`.kernels_tensile`), through the same stitch law as the net.

The force laws are in :mod:`.kernels_forces`, what is measured on the state (areas,
distances, the field, energies) in :mod:`.kernels_geometry`, and in :mod:`.kernels_layout`
(re-exported here) the groups the arrays travel in (``Net``, shared by a batch; ``Launch``,
one run's state and properties; ``Record``, what it writes: named tuples, one argument each)
and the index layout of the parameter, sample and summary arrays. The
integrator (velocity Verlet with multiple time stepping) is described in
:mod:`.kernels_deploy`.

Damping (threads, stitches, drag) depends on the velocity at the time the force is taken,
which velocity Verlet only knows after the kick that needs the force. With ``P_PREDICTOR``
the forces get the predictor v(n+1) ~ v(n+1/2) + (dt/2) a(n), the previous acceleration,
whose error O(dt^2) keeps the scheme second order (tests/test_snap.py measures it); without
it they get the half-step velocity v(n+1/2), first order. The predictor multiplies by zero
when off, so both share one compiled loop. Without damping no force reads the velocity.

The external field (smooth, on orbit a millionth of g) is re-evaluated every
``P_FIELD_EVERY`` outer steps on the integrator's own clock, independent of the sampling,
and held in between; its work is then exactly m a . (change of position) per interval.
No ``fastmath``: results must not depend on how LLVM vectorises or inlines, which keeps
runs bit-reproducible. Every kernel is compiled with ``error_model="numpy"``: Python's model
guards each division with a test for zero that raises, a branch in every force loop that
also keeps LLVM from vectorising it; the numpy model divides as IEEE 754 does, the same bits
wherever the divisor is not zero (``.ci/kernel_identity.py``), and a zero divisor gives an
inf or nan that the divergence check stops. An inlined kernel takes its caller's model, so
a study's own ``njit`` around them (studies/step_profile.py) uses the same.
"""

from tethernet_gym.kernels_batch import run_batch
from tethernet_gym.kernels_deploy import run_deployment
from tethernet_gym.kernels_geometry import expanded_area
from tethernet_gym.kernels_layout import *  # noqa: F403
from tethernet_gym.kernels_tensile import band_force_series

#: The shoelace area of the pilots' polygon, under the name the tests have used.
_expanded_area = expanded_area

__all__ = ["band_force_series", "expanded_area", "run_batch", "run_deployment"]
