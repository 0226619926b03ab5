"""Cache keys that follow inlined code (horde._jit)."""
import sys

from horde._jit import NO_REFCOUNT, source_salt


def test_source_salt_follows_file_content(tmp_path, monkeypatch):
    pkg = tmp_path / "saltpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    mod = pkg / "kern.py"
    mod.write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    a = source_salt("saltpkg.kern")
    assert a == source_salt("saltpkg.kern") and 0 <= a < 2**32
    mod.write_text("X = 2\n")
    assert source_salt("saltpkg.kern") != a
    sys.modules.pop("saltpkg", None)


def test_kernels_are_keyed_to_their_dependencies():
    from experiments.jobs import run
    from horde import arbiter, learners, maps

    mods = maps.KERNEL_MODULES
    assert {"horde.cells", "horde.modalities.base", "horde.modalities.velocity",
            "horde.modalities.place", "horde.modalities.object_vector", "horde.maps"} <= set(mods)
    # the salt is a closure value of each factory-built kernel, so numba's cache key holds it
    for kernel, deps in [(maps.observe_streams, mods[:-1]),
                         (learners.learn_from_body, mods),
                         (arbiter.act, (*mods, "horde.learners")),
                         (run.run_loop, (*mods, "horde.learners", "horde.arbiter",
                                         "envs.waterworld.core", "envs.waterworld.params"))]:
        cells = [c.cell_contents for c in kernel.py_func.__closure__ or ()]
        assert source_salt(*deps) in cells
    assert NO_REFCOUNT in ({"_nrt": False}, {})
