"""experiments.views.inspection and `horde inspect`: the pictures say what the learners learnt.

Tiny agents are trained with the fast loop (well under a second) and
checkpointed in tmp_path; every drawing is written headless (Agg) and checked
for its size in pixels and for not being blank; the arrays behind the
pictures are checked against the agent's own views and against the method
(a learner's value peaks at its own cell; the superposed field points to a
lone GOOD creep).
"""
import os

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from envs.waterworld.params import GameParams  # noqa: E402
from experiments.views import inspection as I  # noqa: E402
from experiments.cli import main  # noqa: E402
from experiments.jobs.run import run  # noqa: E402
from experiments.store import write_run  # noqa: E402
from horde.agents import AgentConfig, BrownianAgent  # noqa: E402
from horde.checkpoint import save  # noqa: E402


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """An N3+N7 agent after 20,000 steps, checkpointed; and one run's results file."""
    d = tmp_path_factory.mktemp("inspect")
    r = run(GameParams(), AgentConfig("N3+N7"), 20_000, 1, keep_agent=True)
    ckpt = save(r.agent, d / "small.agent.npz")
    res = write_run(d / "OUT", "N3+N7", 0, reward=r.reward, good=r.good, bad=r.bad,
                    resets=r.resets, seed=1, seconds=r.seconds)
    return r, ckpt, res


@pytest.fixture(scope="module")
def n7_30k():
    return run(GameParams(), "N7", 30_000, 0, keep_agent=True).agent


@pytest.fixture(scope="module")
def n7_200k():
    return run(GameParams(), "N7", 200_000, 0, keep_agent=True).agent


def fig_px(fig):
    w, h = fig.get_size_inches() * I.DPI
    return int(round(h)), int(round(w))


def assert_png(path, shape):
    img = mpimg.imread(str(path))
    assert img.shape[:2] == shape
    rgb = img[..., :3]
    assert rgb.std() > 0.05  # not blank
    # a picture, not just axes and text: many distinct colours
    assert len(np.unique((rgb.reshape(-1, 3) * 255).astype(np.uint8), axis=0)) > 50
    return img


# --------------------------------------------------------------------------- arrays
def test_learner_value_is_the_agents_view(small):
    agent = small[0].agent
    v = I.learner_value(agent, "N7[3,4]")
    assert v.name == agent.mapset.learner_name("N7[3,4]") and v.label == "N7[3,4]"
    assert v.n == 7 and v.target == (3, 4) and v.extent == agent.extent
    np.testing.assert_array_equal(v.value, agent.value_map("N7[3,4]"))
    np.testing.assert_array_equal(v.greedy, agent.policy_map("N7[3,4]"))
    q = agent.learner("N7[3,4]")
    np.testing.assert_array_equal(v.decisive.ravel(), q.max(axis=1) > q.min(axis=1))
    assert I.learner_value(agent, v.name).label == "N7[3,4]"


def test_value_map_peaks_at_or_next_to_its_target(n7_30k):
    """After 30,000 steps every N7 learner whose cell was reached values the cells around it most."""
    reached = 0
    for k in range(49):
        v = I.learner_value(n7_30k, k)
        if v.value.max() < 0.5:  # its cell was (almost) never entered: nothing learnt yet
            continue
        reached += 1
        peak = np.unravel_index(np.argmax(v.value), v.value.shape)
        assert max(abs(peak[0] - v.target[0]), abs(peak[1] - v.target[1])) <= 1, (k, peak, v.target)
        # and the value falls off with the distance from the target (on average)
        rr, cc = np.mgrid[:7, :7]
        dist = np.maximum(abs(rr - v.target[0]), abs(cc - v.target[1]))
        assert v.value[dist <= 1].mean() > v.value[dist >= 3].mean()
    assert reached >= 40
    centre = I.learner_value(n7_30k, "N7[3,3]")
    assert centre.value.max() > 0.5


def test_combined_field_points_to_a_lone_good_eoi(n7_200k):
    """From > 70% of cells the argmax thrust of Q_tot brings the player closer to a lone +1 creep."""
    agent = n7_200k
    X, Y = I._cell_centres(7, agent.extent)
    for ex_, ey_ in [(113, 113), (40, 40), (200, 60), (60, 190), (180, 200)]:
        f = I.superposed_field(agent, [(ex_, ey_, 1.0)])
        assert f.combined.shape == (7, 7, 4) and f.resolution == 7
        d = I.THRUST_VECTORS[f.combined.argmax(axis=-1)]
        closer = d[..., 0] * (ex_ - X) + d[..., 1] * (ey_ - Y) > 0
        closer &= I._decisive(f.combined)  # a tie is no direction
        own = np.zeros((7, 7), bool)
        own.flat[agent.mapset.maps[0].cell(ex_, ey_)] = True
        frac = closer[~own].mean()
        assert frac > 0.7, ((ex_, ey_), frac)


def test_field_per_map_adds_up_to_the_arbiters_q_tot(small):
    agent = small[0].agent
    eois = [(100.0, 100.0, 1.0), (30.0, 200.0, -1.0), (31.0, 201.0, -1.0)]
    f = I.superposed_field(agent, eois)
    assert set(f.per_map) == {"N3", "N7"} and f.per_map["N3"].shape == (3, 3, 4)
    np.testing.assert_allclose(f.combined, agent.q_field(eois), rtol=1e-12, atol=1e-12)
    # per map: scale_N * sum_i w_i Q_N[s, :, cell(EoI_i)]
    t = agent.table(7)
    cells = [agent.mapset.maps[1].cell(x, y) for x, y, _ in eois]
    want = 49.0 * sum(w * t[:, :, k].astype(np.float64) for (_, _, w), k in zip(eois, cells))
    np.testing.assert_allclose(f.per_map["N7"].reshape(49, 4), want, rtol=1e-12)
    # string EoIs parse the same; a finer sampling agrees with the coarse one at shared points
    g = I.superposed_field(agent, ["100,100,+1", "30,200,-1", "31,201,-1"], resolution=21)
    assert g.combined.shape == (21, 21, 4)
    np.testing.assert_allclose(g.combined[1::3, 1::3], f.combined)


def test_map_values_and_mosaic_layout(small):
    agent = small[0].agent
    v = I.map_values(agent, "N7")
    assert v.shape == (7, 7, 7, 7)
    for tr, tc in [(0, 0), (3, 4), (6, 2)]:
        np.testing.assert_array_equal(v[tr, tc], agent.value_map(f"N7[{tr},{tc}]"))
    m = I.mosaic(v, gap=1)
    assert m.shape == (55, 55)
    np.testing.assert_array_equal(m[3 * 8:3 * 8 + 7, 4 * 8:4 * 8 + 7], v[3, 4])
    assert np.isnan(m[7, :]).all() and np.isnan(m[:, 7]).all()
    assert np.isnan(m).sum() == 55 * 55 - 49 * 49


def test_learning_curve_from_file_result_or_array(small):
    r, _, res = small
    t, acc, smooth = I.learning_curve(res, window=100)
    np.testing.assert_array_equal(t, np.arange(1, 20_001))
    np.testing.assert_array_equal(acc, np.cumsum(r.reward.astype(np.int64)))
    assert smooth[99] == pytest.approx(r.reward[:100].mean())
    assert smooth[-1] == pytest.approx(r.reward[-100:].mean())
    assert np.isnan(smooth[:99]).all()  # no partial windows: a mean of a few steps is a spike
    for src in (r, r.reward):
        t2, acc2, s2 = I.learning_curve(src, window=100)
        np.testing.assert_array_equal(acc2, acc) and np.testing.assert_array_equal(s2, smooth)


def test_learning_curve_has_no_partial_window_spike():
    """A first step of -1, then a quiet +-0.02 curve: the smoothed curve starts at a full window."""
    reward = np.zeros(3000, np.int8)
    reward[0] = -1
    reward[50::50] = 1
    t, acc, smooth = I.learning_curve(reward, window=100)
    full = smooth[~np.isnan(smooth)]
    assert full.size == 3000 - 99 and np.nanmin(smooth) > -0.02
    assert I.learning_curve(reward, window=10_000)[2][-1] == pytest.approx(reward.mean())  # capped


def test_parse_eoi_and_board_size():
    assert I.parse_eoi("120,80,+1") == (120.0, 80.0, 1.0)
    assert I.parse_eoi(" 1.5 , 2 , -1 ") == (1.5, 2.0, -1.0)
    assert I.parse_eoi("10,20") == (10.0, 20.0, 1.0)
    for bad in ("1,2,3,4", "a,b,c", "1", "1,nan,1", "1,2,inf"):
        with pytest.raises(ValueError, match="--eoi"):
            I.parse_eoi(bad)
    assert I.board_size((226.0, 226.0)) == (250, 250)
    assert I.board_size(GameParams(width=400, height=300).extent) == (400, 300)


def test_api_refuses_what_it_cannot_draw(small, tmp_path):
    agent = small[0].agent
    with pytest.raises(ValueError, match="unknown learner"):
        I.learner_value(agent, "N5[0,0]")
    with pytest.raises(ValueError, match="no map N5"):
        I.map_values(agent, 5)
    with pytest.raises(ValueError, match="off the 250 x 250 board"):
        I.superposed_field(agent, [(400.0, 10.0, 1.0)])
    with pytest.raises(ValueError, match="at least one EoI"):
        I.superposed_field(agent, [])
    p = save(BrownianAgent(seed=0), tmp_path / "b.npz")
    with pytest.raises(ValueError, match="no learners"):
        I.load_agent(p)


# --------------------------------------------------------------------------- figures
def test_figures_have_their_declared_size_and_are_not_blank(small, tmp_path):
    agent = small[0].agent
    for name, fig in [("learner", I.plot_learner(agent, "N7[3,4]")),
                      ("map", I.plot_map(agent, 7)),
                      ("field", I.plot_field(agent, [(100, 100, 1), (30, 200, -1)])),
                      ("curve", I.plot_learning_curve(small[0]))]:
        shape = fig_px(fig)
        p = I.save_figure(fig, tmp_path / f"{name}.png")
        assert_png(p, shape)
    # sizes as documented: field = 4.6 in per panel (N3, N7, combined)
    assert fig_px(I.plot_field(agent, [(1, 1, 1)])) == (440, 3 * 460)
    assert fig_px(I.plot_field(agent, [(1, 1, 1)], per_map=False)) == (440, 460)
    assert fig_px(I.plot_learner(agent, 0)) == (520, 640)


def test_map_of_529_learners_is_one_fast_image(tmp_path):
    import time

    agent = run(GameParams(), "N23", 20_000, 0, keep_agent=True).agent
    t0 = time.perf_counter()
    fig = I.plot_map(agent, "N23")
    p = I.save_figure(fig, tmp_path / "n23.png")
    assert time.perf_counter() - t0 < 10.0  # one mosaic image, not 529 axes
    assert len(fig.axes) == 2  # the mosaic and its colour bar
    assert_png(p, (700, 820))


# --------------------------------------------------------------------------- the CLI
def test_cli_learner_map_field_curve_write_pngs(small, capsys):
    r, ckpt, res = small
    agent = r.agent
    cases = [
        (["--learner", "N7[3,4]"], f"small.agent.{agent.mapset.learner_name('N7[3,4]')}_N7-3-4.png",
         I.plot_learner(agent, "N7[3,4]")),
        (["--learner", "learner_2"], "small.agent.learner_2_N3-0-2.png", I.plot_learner(agent, 2)),
        (["--map", "7"], "small.agent.map_N7.png", I.plot_map(agent, 7)),
        (["--map", "N3"], "small.agent.map_N3.png", I.plot_map(agent, 3)),
        (["--map", "N7", "--power", "0.5"], "small.agent.map_N7_power0.5.png",
         I.plot_map(agent, 7, power=0.5)),
        (["--field", "--eoi", "100,100,+1", "--eoi", "30,200,-1"],
         "small.agent.field_100x100+1_30x200-1.png",
         I.plot_field(agent, [(100, 100, 1), (30, 200, -1)])),
    ]
    for argv, name, ref in cases:
        assert main(["inspect", str(ckpt), *argv]) == 0
        out = ckpt.with_name(name)
        assert capsys.readouterr().out.strip() == str(out)
        assert_png(out, fig_px(ref))
    assert main(["inspect", str(res), "--curve"]) == 0
    out = res.with_name("run_0.curve.png")
    assert capsys.readouterr().out.strip() == str(out)
    assert_png(out, fig_px(I.plot_learning_curve(res)))


def test_cli_out_option(small, tmp_path, capsys):
    out = tmp_path / "sub" / "v.png"
    assert main(["inspect", str(small[1]), "--learner", "N3[1,1]", "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert_png(out, (520, 640))


@pytest.mark.parametrize("argv, message", [
    (["--learner", "learner_9999"], "learner_0 .. learner_57"),
    (["--learner", "N5[1,1]"], "unknown learner"),
    (["--map", "5"], "no map N5 in N3+N7; valid maps: 3 (N3), 7 (N7)"),
    (["--map", "seven"], "bad map name"),
    (["--map", "7", "--power", "-1"], "power must be a positive number"),
    (["--field"], "--field needs at least one --eoi"),
    (["--field", "--eoi", "1,2,x"], "bad --eoi '1,2,x'"),
    (["--field", "--eoi", "1,2,3,4"], "bad --eoi"),
    (["--field", "--eoi", "900,2,1"], "off the 250 x 250 board"),
    (["--learner", "0", "--eoi", "1,2,1"], "--eoi goes with --field"),
    (["--learner", "0", "--map", "3"], "choose one of"),
    ([], "choose what to draw"),
    (["--curve"], "holds no rewards"),
])
def test_cli_bad_input_is_one_clear_line(small, capsys, argv, message):
    assert main(["inspect", str(small[1]), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("horde inspect: error: ") and message in err
    assert "\n" not in err and "Traceback" not in err


def test_cli_foreign_files(small, tmp_path, capsys):
    res = small[2]
    assert main(["inspect", str(res), "--learner", "0"]) == 2
    err = capsys.readouterr().err
    assert "not a horde checkpoint" in err and "use --curve" in err
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.zeros(3))
    assert main(["inspect", str(foreign), "--map", "3"]) == 2
    assert "not a horde checkpoint" in capsys.readouterr().err
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    assert main(["inspect", str(junk), "--map", "3"]) == 2
    assert "corrupt" in capsys.readouterr().err
    png = tmp_path / "figure.png"  # a user passing a figure: not "pickled (object) data"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    assert main(["inspect", str(png), "--map", "3"]) == 2
    err = capsys.readouterr().err
    assert f"{png}: not a horde checkpoint" in err and "pickle" not in err
    assert main(["inspect", str(tmp_path / "missing.npz"), "--map", "3"]) == 2
    assert "no checkpoint at" in capsys.readouterr().err
    assert main(["inspect", str(junk), "--curve"]) == 2
    assert "unreadable results file" in capsys.readouterr().err


# --------------------------------------------------------------------------- velocity maps
@pytest.fixture(scope="module")
def velocity_ckpt(tmp_path_factory):
    d = tmp_path_factory.mktemp("inspect_v")
    r = run(GameParams(), AgentConfig("N3+N7v3", velocity_max=400.0), 30_000, 2, keep_agent=True)
    return r.agent, save(r.agent, d / "vel.agent.npz")


def test_velocity_learner_is_a_mosaic_of_one_value_map_per_velocity_cell(velocity_ckpt):
    agent, _ = velocity_ckpt
    view = I.learner_value(agent, "N7v3[3,3]")
    assert view.velocity == 3 and view.value.shape == (3, 3, 7, 7) and view.target == (3, 3)
    assert view.greedy.shape == view.decisive.shape == (3, 3, 7, 7)
    fig = I.plot_learner(agent, "N7v3[3,3]")
    assert len([ax for ax in fig.axes if ax.images]) == 9  # V x V panels of N x N maps
    titles = {ax.get_title() for ax in fig.axes}
    assert "vx [-inf, -133.333), vy [-inf, -133.333)" in titles
    # the map mosaic at a chosen velocity reads that velocity cell of every learner
    at = I.map_values(agent, "N7v3", velocity=(300.0, -300.0))  # velocity cell [0, 2]
    t = agent.table("N7v3").reshape(49, 9, 4, 49)[:, 0 * 3 + 2]
    np.testing.assert_array_equal(at, t.max(axis=1).T.reshape(7, 7, 7, 7))
    assert not np.array_equal(at, I.map_values(agent, "N7v3"))


def test_velocity_field_depends_on_the_chosen_velocity(velocity_ckpt):
    agent, _ = velocity_ckpt
    e = [(100.0, 100.0, 1.0), (30.0, 200.0, -1.0)]
    f0, f1 = I.superposed_field(agent, e), I.superposed_field(agent, e, velocity=(350.0, 0.0))
    assert set(f0.per_map) == {"N3", "N7v3"}
    np.testing.assert_array_equal(f0.per_map["N3"], f1.per_map["N3"])  # no velocity in N3
    assert not np.array_equal(f0.per_map["N7v3"], f1.per_map["N7v3"])
    n3_on_7 = agent.q_field(e, resolution=7, maps=["N3"])
    np.testing.assert_allclose(f1.combined, n3_on_7 + f1.per_map["N7v3"], rtol=1e-12)


def test_cli_velocity_learner_map_and_field(velocity_ckpt, capsys):
    agent, ckpt = velocity_ckpt
    cases = [
        (["--learner", "N7v3[2,4]"], f"vel.agent.{agent.mapset.learner_name('N7v3[2,4]')}"
                                     "_N7v3-2-4.png"),
        (["--map", "N7v3", "--velocity", "200,-100"], "vel.agent.map_N7v3_v200,-100.png"),
        (["--field", "--eoi", "100,100,+1", "--velocity=-50,25"],
         "vel.agent.field_100x100+1_v-50,25.png"),
    ]
    for argv, name in cases:
        assert main(["inspect", str(ckpt), *argv]) == 0
        out = ckpt.with_name(name)
        assert capsys.readouterr().out.strip() == str(out) and out.is_file()
    for argv, match in [(["--map", "N7v3", "--velocity", "fast"], "bad --velocity"),
                        (["--learner", "N7v3[0,0]", "--velocity", "1,1"], "goes with --field"),
                        (["--map", "N7v2"], "no map N7v2")]:
        assert main(["inspect", str(ckpt), *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("horde inspect: error: ") and match in err


def test_eoi_help_documents_the_default_weight(capsys):
    with pytest.raises(SystemExit):
        main(["inspect", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--eoi X,Y[,W]" in text and "default +1 when W is left out" in text
    assert I.parse_eoi("160,60") == (160.0, 60.0, 1.0)
