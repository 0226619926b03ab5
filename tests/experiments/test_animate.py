"""`horde animate`: a GIF of real env steps, one frame per step, headless and not blank."""
import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image, ImageSequence  # noqa: E402

from envs.waterworld.params import GameParams  # noqa: E402
from experiments.views import animate as A  # noqa: E402
from experiments.cli import main  # noqa: E402
from experiments.jobs.run import run  # noqa: E402
from horde.agents import make_agent  # noqa: E402
from horde.checkpoint import load, save  # noqa: E402

STEPS = 12


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    agent = run(GameParams(), "N3+N7", 20_000, 2, keep_agent=True).agent
    return save(agent, tmp_path_factory.mktemp("animate") / "n3n7.npz")


def frames(path):
    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]


def assert_gif(path, n, size):
    with Image.open(path) as im:
        assert im.format == "GIF" and im.size == size and im.n_frames == n
    fs = frames(path)
    for f in (fs[0], fs[-1]):
        assert f.std() > 10 and len(np.unique(f.reshape(-1, 3), axis=0)) > 8  # not blank
    # the board moves: consecutive frames differ
    assert all(np.any(a != b) for a, b in zip(fs, fs[1:]))


def test_cli_fresh_pretrained_agent(tmp_path, capsys):
    out = tmp_path / "run.gif"
    rc = main(["animate", "--agent", "N7", "--steps", str(STEPS), "--train-steps", "20000",
               "--seed", "3", "--grid", "7", "--out", str(out)])
    assert rc == 0
    cap = capsys.readouterr()
    assert cap.out.strip() == str(out)
    assert "render run.gif" in cap.err and f"{STEPS}/{STEPS}" in cap.err  # the tqdm bar
    w = int(A.PANEL_IN * A.DPI)
    assert_gif(out, STEPS, (2 * w, w))  # board + field


def test_cli_from_checkpoint_frozen_and_brownian(ckpt, tmp_path, capsys):
    out = tmp_path / "ck.gif"
    assert main(["animate", "--checkpoint", str(ckpt), "--frozen", "--steps", "8", "--quiet",
                 "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""  # --quiet: no bar
    w = int(A.PANEL_IN * A.DPI)
    assert_gif(out, 8, (2 * w, w))
    out = tmp_path / "b.gif"
    assert main(["animate", "--agent", "brownian", "--steps", "6", "--quiet", "--out", str(out)]) == 0
    assert_gif(out, 6, (w, w))  # the board only: Brownian motion has no field


def test_every_frame_is_a_real_step_of_the_experiment():
    """A fresh agent filmed through the env earns, step for step, the fast loop's rewards."""
    params = GameParams()
    steps = 3000
    agent = make_agent("N7", params.extent, 5)
    rec = A.record(agent, params, steps, 5, with_field=False)
    fast = run(params, "N7", steps, 5, keep_agent=True)
    np.testing.assert_array_equal(np.array(rec.reward), fast.reward.astype(float))
    np.testing.assert_array_equal(agent.q, fast.agent.q)  # and learnt the same
    assert len(rec.player) == len(rec.creeps) == len(rec.action) == steps
    assert rec.total[-1] + rec.reward[-1] == fast.reward.sum()


def test_frozen_agent_does_not_learn(ckpt):
    params = GameParams()
    a = load(ckpt)
    q0 = a.q.copy()
    rec = A.record(a, params, 50, 0, frozen=True)
    np.testing.assert_array_equal(a.q, q0)
    assert len(rec.value) == 50 and rec.value[0].shape == (7, 7)
    b = load(ckpt)
    A.record(b, params, 50, 0)
    assert not np.array_equal(b.q, q0) and b.steps > a.steps


@pytest.mark.parametrize("argv, message", [
    (["--out", "x.png"], "name it *.gif"),
    (["--steps", "0"], "--steps must be"),
    (["--agent", "N7+N7"], "listed twice"),
    (["--grid", "0"], "--grid must be"),
    (["--checkpoint", "CKPT", "--agent", "N7"], "disagrees with the checkpoint's agent N3+N7"),
    (["--checkpoint", "CKPT", "--train-steps", "10"], "--train-steps is for a fresh agent"),
    (["--checkpoint", "FOREIGN"], "not a horde checkpoint"),
    (["--checkpoint", "MISSING"], "no checkpoint at"),
])
def test_cli_bad_input_is_one_clear_line(ckpt, tmp_path, capsys, argv, message):
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.zeros(2))
    subst = {"CKPT": str(ckpt), "FOREIGN": str(foreign), "MISSING": str(tmp_path / "nope.npz")}
    argv = [subst.get(a, a) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "x.gif")]
    assert main(["animate", "--quiet", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("horde animate: error: ") and message in err and "\n" not in err
    assert not (tmp_path / "x.gif").exists()


def test_default_grid_is_the_coarsest_map(ckpt, tmp_path, monkeypatch):
    """N3+N7 draws the N3 grid unless --grid says otherwise (the finest map's grid hides the board)."""
    seen = {}

    def fake_render(rec, params, out, *, grid=None, **kw):
        seen["grid"] = grid
        return out

    monkeypatch.setattr(A, "render_gif", fake_render)
    A.animate(checkpoint=ckpt, steps=2, out=tmp_path / "g.gif", progress=False)
    assert seen["grid"] == 3
    A.animate(checkpoint=ckpt, steps=2, out=tmp_path / "g.gif", grid=7, progress=False)
    assert seen["grid"] == 7
    A.animate(agent="brownian", steps=2, out=tmp_path / "g.gif", progress=False)
    assert seen["grid"] is None


def test_a_png_as_checkpoint_is_not_a_horde_checkpoint(tmp_path, capsys):
    png = tmp_path / "run.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    assert main(["animate", "--checkpoint", str(png), "--out", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert f"{png}: not a horde checkpoint" in err and "pickle" not in err
