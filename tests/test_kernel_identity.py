"""The kernel still gives the bits of the kernel that computed the committed results.

``.ci/kernel_identity.py`` runs every preset at x = 0 and x*, a batch, a sub-cycled stiff
preset, launches with start noise, the drag, gravity and no-predictor branches, the envs and
the tensile kernel, and compares a SHA-256 of every output array with
``results/kernel_identity/kernel_digests.json`` (recorded at commit cf33333, the sixth
session's engine with the damper onsets located). A refactor or a speed-up that changes one
bit of one output fails here, naming the case and the array. The digests only hold on the
machine and numba that made them: elsewhere the test skips.
"""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "results" / "kernel_identity"
_spec = importlib.util.spec_from_file_location("kernel_identity", ROOT / ".ci/kernel_identity.py")
assert _spec is not None and _spec.loader is not None
kernel_identity = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(kernel_identity)


@pytest.mark.slow
def test_every_kernel_output_is_bit_identical_to_the_record(capsys):
    doc = json.loads((RECORD / kernel_identity.DIGESTS).read_text())
    if doc["machine"] != kernel_identity._machine():
        pytest.skip(f"digests recorded on {doc['machine']!r}")
    status = kernel_identity.main(["--check", str(RECORD)])
    assert status == 0, capsys.readouterr().out
