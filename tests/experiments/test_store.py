"""Results store: atomic run files, loading without pickle, manifest refusal and extension."""
import dataclasses
import json

import numpy as np
import pytest

from experiments import store
from experiments.config import PRESETS


def _write(out, agent="N7", run=0, steps=50, seed=1):
    r = np.zeros(steps, np.int8)
    r[::7] = 1
    return store.write_run(out, agent, run, reward=r, good=8, bad=1, resets=0, seed=seed, seconds=0.5)


def test_write_and_load(tmp_path):
    p = _write(tmp_path, run=3)
    assert p == tmp_path / "N7" / "run_3.npz"
    d = store.load_run(p)
    assert d["reward"].dtype == np.int8 and d["reward"].shape == (50,)
    assert (d["good"], d["bad"], d["resets"], d["seed"], d["run"], d["agent"]) == (8, 1, 0, 1, 3, "N7")
    assert store.run_complete(tmp_path, "N7", 3, 50)
    assert not store.run_complete(tmp_path, "N7", 3, 51)
    assert not store.run_complete(tmp_path, "N7", 3, 50, checkpoint=True)
    assert store.list_runs(tmp_path, "N7") == [3]
    assert not list((tmp_path / "N7").glob(".*"))  # no temp file left


def test_truncated_file_is_not_complete(tmp_path):
    p = _write(tmp_path)
    p.write_bytes(p.read_bytes()[:40])
    assert not store.run_complete(tmp_path, "N7", 0, 50)
    with pytest.raises(ValueError, match="unreadable"):
        store.load_run(p)


def test_failed_write_leaves_nothing(tmp_path):
    with pytest.raises(ValueError):
        store.write_run(tmp_path, "N7", 0, reward=np.zeros(5, np.float32), good=0, bad=0, resets=0,
                        seed=0, seconds=0)
    with pytest.raises(RuntimeError):
        with store.atomic_path(tmp_path / "N7" / "run_1.npz") as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError
    assert list((tmp_path / "N7").iterdir()) == []


def test_load_agent_stacks(tmp_path):
    for i in range(3):
        _write(tmp_path, run=i, seed=i)
    a = store.load_agent(tmp_path, "N7")
    assert a["reward"].shape == (3, 50) and list(a["seed"]) == [0, 1, 2]


def test_manifest_refuses_other_config_and_extends(tmp_path):
    cfg = dataclasses.replace(PRESETS["multi-res"], runs=2, steps=100)
    m = store.prepare_dir(tmp_path, cfg)
    assert m["config"]["steps"] == 100 and "package" in m["code_version"]
    json.loads((tmp_path / "manifest.json").read_text())
    with pytest.raises(ValueError) as e:
        store.prepare_dir(tmp_path, dataclasses.replace(cfg, steps=200, alpha=0.5))
    assert "steps: 100 -> 200" in str(e.value) and "alpha: 0.1 -> 0.5" in str(e.value)
    m = store.prepare_dir(tmp_path, dataclasses.replace(cfg, runs=5, agents=("N7", "N50")))
    assert m["config"]["runs"] == 5
    assert m["config"]["agents"] == ["N3", "N7", "N23", "N3+N7+N23", "N50"]
    assert store.manifest_config(tmp_path).runs == 5


def test_runs_without_manifest_are_refused(tmp_path):
    _write(tmp_path)
    with pytest.raises(ValueError, match="no manifest"):
        store.prepare_dir(tmp_path, PRESETS["multi-res"])


def test_stale_temps_of_killed_writers_are_removed_and_runs_kept(tmp_path):
    cfg = dataclasses.replace(PRESETS["multi-res"], runs=2, steps=50)
    store.prepare_dir(tmp_path, cfg)
    _write(tmp_path, run=0)
    d = tmp_path / "N7"
    stale = [d / ".run_1.npz.x1y2.tmp.npz", d / "run_1.agent.npz.q9.tmp"]  # what a SIGKILLed writer leaves
    for f in stale:
        f.write_bytes(b"half")
    assert store.remove_stale_temps(tmp_path) == 2
    assert sorted(f.name for f in d.iterdir()) == ["run_0.npz"]
    assert store.remove_stale_temps(tmp_path / "absent") == 0
    stale[0].write_bytes(b"half")
    store.prepare_dir(tmp_path, cfg)  # a restart sweeps them too
    assert store.list_runs(tmp_path, "N7") == [0] and not stale[0].exists()


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_follow_the_umask(tmp_path, umask, mode):
    """Run files and the manifest get 0o666 minus the umask, like figures and reports (not mkstemp's 0o600)."""
    import os
    import stat

    old = os.umask(umask)
    try:
        store.prepare_dir(tmp_path / "o", dataclasses.replace(PRESETS["multi-res"], runs=1, steps=50))
        run = _write(tmp_path / "o")
        with store.atomic_path(tmp_path / "o" / "other.json", suffix=".json") as tmp:
            tmp.write_text("{}")
    finally:
        os.umask(old)
    for p in (run, tmp_path / "o" / "manifest.json", tmp_path / "o" / "other.json"):
        assert stat.S_IMODE(p.stat().st_mode) == mode, (p.name, oct(p.stat().st_mode))
