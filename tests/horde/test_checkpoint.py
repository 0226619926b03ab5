"""Checkpoints (horde.checkpoint): exact round trip, refusal of bad files, inspection."""
import json
import zipfile

import numpy as np
import pytest

from envs.waterworld.params import GameParams
from experiments.jobs.run import run
from horde.agents import AgentConfig, BrownianAgent
from horde.checkpoint import CheckpointError, load, save


@pytest.fixture(scope="module")
def trained():
    return run(GameParams(), AgentConfig("N3+N7", gamma=0.8, scale="n"), 20_000, 3,
               keep_agent=True).agent


def test_round_trip_exact(trained, tmp_path):
    p = save(trained, tmp_path / "a.npz")
    a = load(p)
    assert a.q.dtype == np.float32 and np.array_equal(a.q, trained.q)
    assert a.q.tobytes() == trained.q.tobytes()
    assert a.config == trained.config and a.steps == trained.steps == 20_000
    assert a.extent == trained.extent and a.scales.tolist() == trained.scales.tolist()
    # the generator continues where it stopped
    assert a.rng.bit_generator.state == trained.rng.bit_generator.state
    for learner in ("learner_0", "N7[3,4]", 57):
        np.testing.assert_array_equal(a.value_map(learner), trained.value_map(learner))
    meta = json.loads(str(np.load(p, allow_pickle=False)["metadata"]))
    assert meta["format"] == "horde-checkpoint" and meta["maps"] == ["N3", "N7"]
    assert meta["agent"]["gamma"] == 0.8 and meta["steps"] == 20_000
    assert {"package_version", "format_version"} <= set(meta)


def test_inspection_of_loaded_agent(trained, tmp_path):
    a = load(save(trained, tmp_path / "a.npz"))
    v = a.value_map("N7[3,4]")
    assert v.shape == (7, 7) and v.dtype == np.float32
    np.testing.assert_array_equal(v, a.learner("N7[3,4]").max(axis=1).reshape(7, 7))
    assert v[3, 4] == v.max()  # its own cell is where its value peaks
    pol = a.policy_map("N7[3,4]")
    assert pol.shape == (7, 7) and pol.dtype == np.int64 and set(np.unique(pol)) <= {0, 1, 2, 3}
    f = a.q_field([(100.0, 100.0, 1.0), (30.0, 200.0, -1.0)])
    assert f.shape == (7, 7, 4)
    # the field equals the arbiter's Q_tot at the cell centres
    out = a.q_tot((3.5 * 226 / 7, 2.5 * 226 / 7),
                  np.array([[100.0, 100.0, 1.0], [30.0, 200.0, -1.0]]))
    np.testing.assert_array_equal(f[2, 3], out)
    with pytest.raises(ValueError, match="learner_0 .. learner_57"):
        a.value_map("N23[0,0]")


def test_never_overwrites_without_asking(trained, tmp_path):
    p = save(trained, tmp_path / "a.npz")
    with pytest.raises(FileExistsError):
        save(trained, p)
    save(trained, p, overwrite=True)
    assert list(tmp_path.iterdir()) == [p]  # no temporary files left behind


def test_brownian_round_trip(tmp_path):
    b = BrownianAgent(seed=4)
    b.act()
    c = load(save(b, tmp_path / "b.npz"))
    assert isinstance(c, BrownianAgent) and c.act() == b.act()


def _refused(path):
    with pytest.raises(CheckpointError):
        load(path)


def test_refuses_truncated_corrupt_and_foreign(trained, tmp_path):
    p = save(trained, tmp_path / "a.npz")
    data = p.read_bytes()
    for cut in (10, len(data) // 2, len(data) - 30):
        t = tmp_path / f"cut{cut}.npz"
        t.write_bytes(data[:cut])
        _refused(t)
    # flipped bytes inside the tables
    with zipfile.ZipFile(p) as z:
        info = z.getinfo("tables.npy")
    b = bytearray(data)
    mid = info.header_offset + 200 + info.file_size // 2
    b[mid : mid + 8] = b"\x13\x37\x13\x37\x13\x37\x13\x37"
    (tmp_path / "flip.npz").write_bytes(bytes(b))
    _refused(tmp_path / "flip.npz")
    # not a zip, and a foreign .npz
    (tmp_path / "junk.npz").write_bytes(b"hello, not a checkpoint" * 10)
    _refused(tmp_path / "junk.npz")
    np.savez(tmp_path / "foreign.npz", x=np.arange(3))
    _refused(tmp_path / "foreign.npz")
    # right shape of file, wrong content of metadata
    np.savez(tmp_path / "meta.npz", tables=np.zeros(3, np.float32), metadata=np.array("{}"))
    _refused(tmp_path / "meta.npz")
    m = json.loads(str(np.load(p)["metadata"]))
    m["format_version"] = 99
    np.savez(tmp_path / "future.npz", tables=trained.q, metadata=np.array(json.dumps(m)))
    with pytest.raises(CheckpointError, match="version 99"):
        load(tmp_path / "future.npz")
    # an object array would need pickle: refused, never unpickled
    np.savez(tmp_path / "pickle.npz", tables=np.array([object()]), metadata=np.array("{}"))
    _refused(tmp_path / "pickle.npz")
    assert issubclass(CheckpointError, ValueError)


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600)])
def test_saved_checkpoint_follows_the_umask(tmp_path, umask, mode):
    import os
    import stat

    from horde.agents import NeoRLAgent

    old = os.umask(umask)
    try:
        p = save(NeoRLAgent((3,), seed=0), tmp_path / "a.npz")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == mode


def test_a_png_is_not_a_horde_checkpoint(tmp_path):
    png = tmp_path / "f.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    with pytest.raises(CheckpointError, match="not a horde checkpoint") as e:
        load(png)
    assert "pickle" not in str(e.value)
