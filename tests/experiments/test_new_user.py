"""What a new user trips over: one error line for bad paths, run files that contradict their
path, incomplete runs reported, honest help texts, speeds, titles and screen summaries."""
import dataclasses
import os
import re
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from experiments import cli, store
from experiments.config import PRESETS
from experiments.jobs import batch
from experiments.seeds import run_seed

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def no_ray(monkeypatch):
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray was started"))


def _error_line(capsys, cmd):
    """The one line a refused command printed on stderr (and nothing else)."""
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"horde {cmd}: error: "), err
    assert "Traceback" not in err
    return lines[0]


def _results(out, agents=("N3", "N7"), runs=2, steps=50, seed=0, name="multi-res"):
    """A results directory written as `horde run` writes one: manifest, runs with their own seeds."""
    cfg = dataclasses.replace(PRESETS["multi-res"], name=name, agents=tuple(agents), runs=runs, steps=steps,
                              seed=seed)
    store.prepare_dir(out, cfg)
    rng = np.random.default_rng(1)
    for a in agents:
        for i in range(runs):
            store.write_run(out, a, i, reward=rng.integers(-1, 2, steps).astype(np.int8), good=1, bad=1,
                            resets=0, seed=run_seed(seed, a, i), seconds=0.1)
    return cfg


# --------------------------------------------------------------------------- paths
@pytest.mark.parametrize("argv", [
    ["run", "multi-res", "--agents", "N3", "--runs", "1", "--steps", "10"],
    ["reproduce", "--set", "steps=10", "--set", "runs=1"],
    ["sweep", "--grid", "alpha=0.1,0.2", "--agents", "N3", "--runs", "1", "--steps", "10"],
    ["ablate", "--causes", "reward_win=0", "--runs", "1", "--steps", "10", "--no-pairs"],
])
@pytest.mark.parametrize("below", [False, True])
def test_out_naming_a_file_is_one_error_line(no_ray, tmp_path, capsys, argv, below):
    f = tmp_path / "afile"
    f.write_text("not a directory")
    out = f / "sub" if below else f
    assert cli.main(argv + ["--out", str(out)]) == 2
    line = _error_line(capsys, argv[0])
    assert f"--out {out}: not a directory" in line and "give a new directory" in line
    if below:
        assert f"({f} is a file)" in line
    assert f.read_text() == "not a directory"


def test_report_output_naming_a_directory_is_one_error_line(tmp_path, capsys):
    _results(tmp_path / "r")
    d = tmp_path / "existing"
    d.mkdir()
    for cmd in ("report", "sweep-report", "ablate-report"):
        assert cli.main([cmd, str(tmp_path / "r"), "-o", str(d)]) == 2
        line = _error_line(capsys, cmd)
        assert f"--output {d}: a directory; give a file name" in line
    # a missing folder above the file is made
    assert cli.main(["report", str(tmp_path / "r"), "-o", str(tmp_path / "new" / "r.md")]) == 0
    assert (tmp_path / "new" / "r.md").read_text().startswith("# neoRL")


@pytest.mark.parametrize("cmd, what", [("sweep-report", "sweep.json"), ("ablate-report", "ablate.json"),
                                       ("baselines-report", "manifest.json"), ("report", "no such results"),
                                       ("plot", "no such results")])
def test_reading_commands_given_a_file_say_so(tmp_path, capsys, cmd, what):
    f = tmp_path / "afile"
    f.write_text("x")
    assert cli.main([cmd, str(f)]) == 2
    line = _error_line(capsys, cmd)
    assert str(f) in line and what in line


def test_inspect_out_without_suffix_or_a_directory_writes_what_it_prints(tmp_path, capsys):
    _results(tmp_path / "r", steps=300)
    run = str(tmp_path / "r" / "N7" / "run_0.npz")
    assert cli.main(["inspect", run, "--curve", "--out", str(tmp_path / "NAME")]) == 0
    printed = capsys.readouterr().out.strip()
    assert printed == str(tmp_path / "NAME.png") and Path(printed).stat().st_size > 0
    assert not (tmp_path / "NAME").exists()
    d = tmp_path / "figs"
    d.mkdir()
    assert cli.main(["inspect", run, "--curve", "--out", str(d)]) == 0
    printed = Path(capsys.readouterr().out.strip())
    assert printed.parent == d and printed.name == "run_0.curve.png" and printed.stat().st_size > 0


def test_oserror_from_a_command_is_one_line(monkeypatch, capsys):
    def refuse(args):
        raise PermissionError(13, "Permission denied", "/nowhere/x")

    parser = cli.build_parser
    monkeypatch.setattr(cli, "build_parser", lambda: _with_func(parser(), refuse))
    assert cli.main(["plot", "x"]) == 1
    assert _error_line(capsys, "plot") == "horde plot: error: /nowhere/x: Permission denied"


def _with_func(parser, func):
    parser.set_defaults(func=func)
    for action in parser._subparsers._group_actions:
        for sub in action.choices.values():
            sub.set_defaults(func=func)
    return parser


# --------------------------------------------------------------------------- run files and their paths
def test_a_copied_run_file_is_refused_by_report_and_by_run(no_ray, tmp_path, capsys):
    out = tmp_path / "r"
    _results(out)
    shutil.copy(out / "N3" / "run_0.npz", out / "N7" / "run_1.npz")
    assert cli.main(["report", str(out)]) == 2
    line = _error_line(capsys, "report")
    assert f"{out / 'N7' / 'run_1.npz'} is not the run its path says" in line
    assert "agent 'N3' in the file, 'N7' by its folder" in line
    assert "run index 0 in the file, 1 by its name" in line
    # horde run does not count it as done, nor overwrite it: it refuses, before any Ray work
    argv = ["run", "multi-res", "--agents", "N3,N7", "--runs", "2", "--steps", "50", "--out", str(out)]
    assert cli.main(argv) == 2
    assert "agent 'N3' in the file, 'N7' by its folder" in _error_line(capsys, "run")


def test_a_run_file_with_another_seed_is_refused(tmp_path, capsys):
    out = tmp_path / "r"
    _results(out)
    d = store.load_run(out / "N7" / "run_1.npz")
    store.write_run(out, "N7", 1, reward=d["reward"], good=0, bad=0, resets=0, seed=12345, seconds=0.1)
    assert cli.main(["plot", str(out)]) == 2
    line = _error_line(capsys, "plot")
    assert f"seed 12345 in the file, {run_seed(0, 'N7', 1)} = run_seed(experiment seed, 'N7', 1)" in line
    with pytest.raises(ValueError, match="seed 12345"):
        store.run_complete(out, "N7", 1, 50, seed=run_seed(0, "N7", 1))
    assert store.run_complete(out, "N7", 0, 50, seed=run_seed(0, "N7", 0))


def test_a_short_run_is_reported_left_out_and_run_again(tmp_path, capsys):
    out = tmp_path / "r"
    cfg = _results(out)
    store.write_run(out, "N7", 1, reward=np.ones(40, np.int8), good=0, bad=0, resets=0,
                    seed=run_seed(0, "N7", 1), seconds=0.1)
    assert cli.main(["report", str(out)]) == 0
    cap = capsys.readouterr()
    warning = [ln for ln in cap.err.splitlines() if "warning" in ln]
    assert len(warning) == 1
    assert f"{out / 'N7' / 'run_1.npz'} holds 40 rewards, the manifest says 50 steps: left out" in warning[0]
    assert "| N7 | 1 | 50 |" in cap.out  # one run of N7 in the table
    assert "Left out: 1 incomplete run" in cap.out and "run_1.npz` (40 rewards" in cap.out
    rows = batch.summarize(out)
    assert [r["left_out"] for r in rows] == [0, 1]
    assert "(1 incomplete run file left out)" in batch.format_summary(rows)
    capsys.readouterr()
    # `horde run` treats it as not done: its run is planned again
    tasks, skipped = batch.plan(cfg, out)
    assert [(t.agent, t.runs) for t in tasks] == [("N7", (1,))] and skipped == 3


def test_run_files_with_leading_zeros_are_not_runs(tmp_path):
    _results(tmp_path, agents=("N7",), runs=1)
    shutil.copy(tmp_path / "N7" / "run_0.npz", tmp_path / "N7" / "run_00.npz")
    assert store.list_runs(tmp_path, "N7") == [0]


# --------------------------------------------------------------------------- help texts and values
def test_cluster_install_is_the_command_that_works_from_the_clone(capsys):
    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    text = capsys.readouterr().out
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for where in (text, readme, batch.__doc__):
        assert "neorl-horde[cluster]" not in where
        assert 'pip install -e ".[cluster]"' in where


def test_a_swap_the_run_never_reaches_is_refused(no_ray, tmp_path, capsys):
    argv = ["run", "multi-res", "--agents", "N7", "--set", "swap_rewards_at=200000", "--steps", "20000",
            "--out", str(tmp_path / "o")]
    assert cli.main(argv) == 2
    line = _error_line(capsys, "run")
    assert "swap_rewards_at=200000 with steps=20000" in line and "0 .. 19999" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("steps, runs", [(1, 1), (1, 2), (4, 2)])
def test_report_of_very_short_runs_warns_nothing(tmp_path, capsys, steps, runs):
    out = tmp_path / "r"
    _results(out, agents=PRESETS["multi-res"].agents, runs=runs, steps=steps)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cli.main(["report", str(out)]) == 0
        text = capsys.readouterr().out
        assert cli.main(["report", str(out), "--format", "json"]) == 0
    row = next(ln for ln in text.splitlines() if ln.startswith("| N7 |"))
    assert "| – |" in row  # the last 10% of a run this short: not estimable
    assert "**not estimable**: – (null in JSON)" in text
    assert "n/a |" not in row and "nan" not in text


# --------------------------------------------------------------------------- ablate
def test_ablate_help_lists_only_causes_it_accepts(capsys):
    from experiments.jobs import ablate

    with pytest.raises(SystemExit):
        cli.main(["ablate", "--help"])
    text = capsys.readouterr().out
    assert "marked on" not in text and "default: all of them" in text
    params = text.split("run parameters:")[1].split(".")[0]
    assert not {"mono", "dqn", "ppo"} & set(re.findall(r"\w+", params))
    for cause in ("mono.alpha=0.5", "mono=1", "dqn.learning_rate=1e-3"):
        with pytest.raises(ValueError, match="horde run baselines --set"):
            ablate.parse_cause(cause)
    for key in ablate.CAUSE_KEYS:  # every key listed is a cause
        assert key in params


def test_ablate_legend_names_the_steps_run(tmp_path, monkeypatch):
    import matplotlib.figure

    from experiments.jobs import ablate

    seen = {}
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda fig, path, **k: seen.setdefault("labels", [t.get_text() for ax in fig.axes
                                                                          if ax.get_legend()
                                                                          for t in ax.get_legend().get_texts()]))
    c5 = {"ratio": 1.2, "ci95": [1.0, 1.4]}
    row = {"cause": "baseline", "present": True, "per_decision": {"c5": c5, "totals": {}, "steps": 2_000},
           "equal_time": {"c5": c5}}
    rep = {"rows": [row], "experiments": {"single-res": {"runs": 2, "steps": 2_000}}}
    ablate.plot_ablation(rep, tmp_path / "a.png")
    assert "2,000 decisions" in seen["labels"] and not any("150,000" in t for t in seen["labels"])


def test_ablate_screen_summary_has_a_legend_and_the_markdown_words():
    from experiments.jobs import ablate

    rows = [{"cause": "baseline", "present": True, "moved": [], "moved_away": [],
             "per_decision": {"verdicts": ["holds", "does not hold", "inconclusive", "inconclusive",
                                           "does not hold"]}},
            {"cause": "frame_skip=2", "present": True, "moved": [], "moved_away": [4],
             "per_decision": {"verdicts": ["inconclusive", "does not hold", "inconclusive", "inconclusive",
                                           "does not hold"]}},
            {"cause": "absent", "present": False}]
    lines = ablate.screen_summary({"rows": rows})
    assert "✓ holds, ✗ does not hold, ? inconclusive" in lines[0]
    assert lines[1].split() == ["cause", "1", "2", "3", "4", "5", "moves"]
    assert lines[2].split() == ["baseline", "✓", "✗", "?", "?", "✗", "–"]
    assert lines[3].endswith("? ✗ ? ? ✗  – (away: 4)")
    assert ablate.moved_text(rows[1]) == "– (away: 4)" and len(lines) == 4


# --------------------------------------------------------------------------- plots
def test_plot_titles_follow_the_agents_not_the_preset(tmp_path, monkeypatch):
    from experiments.views import plots

    assert plots.title_of(PRESETS["multi-res"].agents) == "Experiment 2, multiple resolutions"
    assert plots.title_of(reversed(PRESETS["single-res"].agents)) == "Experiment 1, single resolution"
    assert plots.title_of(["N7v3"]) == "N7v3"
    assert plots.title_of(["brownian", "N10"]) == "Brownian motion, N10"
    many = [f"N{k}" for k in range(3, 11)]
    assert plots.title_of(many) == "N3, N4, N5, N6, N7 and 3 more"
    titles = []
    monkeypatch.setattr(plots, "plot_accumulated", lambda data, d, title: titles.append(title) or [])
    monkeypatch.setattr(plots, "plot_per_step", lambda data, d, w, title, **kw: titles.append(title) or [])
    monkeypatch.setattr(plots, "plot_discretization", lambda d: [])
    _results(tmp_path / "multi-res", agents=("N7v3",), name="multi-res")
    plots.plot_dir(tmp_path / "multi-res")
    assert titles and all(t.startswith("N7v3: ") for t in titles), titles


# --------------------------------------------------------------------------- play, pettingzoo
@pytest.mark.parametrize("argv", [["play", "--render", "human", "--steps", "5"],
                                  ["pettingzoo", "--render", "human", "--steps", "5"]])
def test_render_human_without_a_display_is_refused(monkeypatch, capsys, argv):
    from experiments.views import display

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(display.sys, "platform", "linux")
    assert cli.main(argv) == 2
    line = _error_line(capsys, argv[0])
    assert "--render human: no display here (neither DISPLAY nor WAYLAND_DISPLAY is set)" in line
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    assert cli.main(argv) == 2
    assert "matplotlib's backend is Agg, which draws no window" in _error_line(capsys, argv[0])


def test_window_problem_knows_where_a_window_opens():
    from experiments.views.display import window_problem

    assert window_problem({"DISPLAY": ":0"}, "linux", backend="TkAgg") is None
    assert window_problem({"WAYLAND_DISPLAY": "wayland-0"}, "linux", backend="") is None
    assert window_problem({}, "darwin", backend="macosx") is None
    assert window_problem({}, "linux", backend="TkAgg").startswith("no display")
    assert "svg" in window_problem({"MPLBACKEND": "svg"}, "win32", backend="")


def test_play_speed_leaves_the_first_step_out(capsys):
    from experiments.views import play

    r = play.play("brownian", steps=50, progress=False)
    assert 0 < r["first_step_seconds"] < r["seconds"]
    assert r["steps_per_s"] == pytest.approx(49 / (r["seconds"] - r["first_step_seconds"]), rel=1e-3)
    one = play.play("brownian", steps=1, progress=False)
    assert one["steps_per_s"] != one["steps_per_s"]  # NaN
    assert play.speed_text(one["steps_per_s"], "x").startswith("no speed x from one step")
    assert cli.main(["play", "--steps", "20", "--quiet"]) == 0
    assert "steps/s through env.step (from step 2 on: step 1 compiles the kernels)" in capsys.readouterr().out


def test_pettingzoo_speed_leaves_the_first_step_out():
    from experiments.jobs.pettingzoo_demo import demo

    r = demo("N3", steps=30, progress=False)
    assert 0 < r["first_step_seconds"] < r["seconds"]
    assert r["steps_per_s"] == pytest.approx(29 / (r["seconds"] - r["first_step_seconds"]), rel=1e-3)


# --------------------------------------------------------------------------- batch jobs
def test_ctrl_c_says_what_is_kept_and_how_to_resume(no_ray, tmp_path, capsys, monkeypatch):
    out = tmp_path / "o"
    _results(out, agents=("N3",), runs=2, steps=50)

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(batch, "_dispatch", interrupted)
    argv = ["run", "multi-res", "--agents", "N3", "--runs", "5", "--steps", "50", "--out", str(out)]
    assert cli.main(argv) == 130
    err = capsys.readouterr().err.strip()
    assert err == (f"horde run: interrupted: 2 finished runs kept in {out} (the runs in flight are lost); "
                   f"run the same command again to resume")


def test_the_first_progress_bar_says_the_kernels_compile(ray_session, tmp_path):
    import io

    bar = io.StringIO()
    cfg = dataclasses.replace(PRESETS["multi-res"], agents=("N3",), runs=1, steps=50)
    outcome = batch.run_experiment(cfg, tmp_path / "o", file=bar)
    assert outcome.done == 1 and not outcome.failed
    assert bar.getvalue().count("first runs compile the kernels (a minute or two on a cold cache)") >= 1


# --------------------------------------------------------------------------- animate, README
def test_animate_writes_under_results_by_default():
    args = cli.build_parser().parse_args(["animate"])
    assert args.out == "results/run.gif"
    lines = (ROOT / ".gitignore").read_text().split()
    assert "results/" in lines and "/*.gif" in lines
    assert "--out run.gif" not in (ROOT / "README.md").read_text(encoding="utf-8")


def test_readme_drives_the_horde_with_horde_policy():
    """The README's code block of the three doors runs as written, HordePolicy included."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = next(b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "HordePolicy" in b)
    for wrapper in ("clip_reward_v0", "frame_stack_v2", "delay_observations_v0", "sticky_actions_v0",
                    "dtype_v0", "normalize_obs_v0", "black_death_v3", "pad_observations_v0",
                    "pettingzoo_env_to_vec_env_v1"):
        assert f"`{wrapper}`" in readme
    # the same code, shorter: 50 steps through each step-by-step door, 2,000 through the fast one
    block = block.replace("range(1000)", "range(50)").replace("steps=150_000", "steps=2_000")
    scope = {}
    cwd = os.getcwd()
    try:
        os.chdir(ROOT)
        exec(compile(block, "README.md", "exec"), scope)
    finally:
        os.chdir(cwd)
    assert scope["policy"].agent.steps == 50 and scope["agent"].steps == 50
    assert scope["result"].reward.shape == (2_000,)
