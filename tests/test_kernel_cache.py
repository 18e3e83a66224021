"""The kernels' cache stamp covers every kernel source, not only the entry point's file."""

from pathlib import Path

from tethernet_gym import kernel_cache
from tethernet_gym import kernels as K


def test_every_entry_point_is_stamped_with_all_kernel_sources():
    """Fails with numba's own locator: ``run_batch``'s stamp would then be the mtime and
    size of kernels_batch.py alone, so a change to the force laws it inlines would load a
    stale ``run_batch`` beside a recompiled ``run_deployment``."""
    digest = kernel_cache.sources_digest(kernel_cache.kernel_sources())
    for entry in (K.run_deployment, K.run_batch, K.band_force_series):
        locator = entry._cache._impl._locator
        assert locator.get_source_stamp() == digest, entry
    names = {p.name for p in kernel_cache.kernel_sources()}
    assert {"kernels_forces.py", "kernels_batch.py", "kernels_deploy.py"} <= names


def test_the_digest_changes_with_any_source(tmp_path: Path):
    a = tmp_path / "kernels_a.py"
    b = tmp_path / "kernels_b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    before = kernel_cache.sources_digest(kernel_cache.kernel_sources(tmp_path))
    b.write_text("y = 3\n")
    assert kernel_cache.sources_digest(kernel_cache.kernel_sources(tmp_path)) != before


def test_functions_outside_the_package_keep_numba_s_locator(tmp_path: Path):
    from numba.core import caching

    for cls in caching.CacheImpl._locator_classes:
        if getattr(cls, "_tethernet_stamp", None):
            assert cls.from_function(test_the_digest_changes_with_any_source, __file__) is None
