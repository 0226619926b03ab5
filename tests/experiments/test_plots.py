"""Figures are written as non-empty PNG and PDF files from saved results."""
import numpy as np

from experiments import store
from experiments.views import plots
from experiments.config import ExperimentConfig
from experiments.seeds import run_seed
from experiments.seeds import run_seed


def test_curves():
    r = np.zeros((3, 1000), np.int8)
    r[:, ::10] = 1
    t, m, lo, hi = plots.accumulated_curves(r)
    assert t[-1] == 1000 and m[-1] == 100 and np.all(lo <= m) and np.all(m <= hi)
    t, y = plots.per_step_curve(r, 100)
    assert t[0] == 100 and np.allclose(y, 0.1)


def test_plot_dir_writes_figures(tmp_path):
    agents = ("N3", "N7", "N23", "N3+N7+N23")
    store.prepare_dir(tmp_path, ExperimentConfig(name="multi-res", agents=agents, runs=2, steps=2000))
    rng = np.random.Generator(np.random.PCG64(1))
    for a in agents:
        for i in range(2):
            store.write_run(tmp_path, a, i, reward=(rng.random(2000) < 0.02).astype(np.int8), good=0, bad=0,
                            resets=0, seed=run_seed(0, a, i), seconds=0.0)
    paths = plots.plot_dir(tmp_path, window=100)
    names = sorted(p.name for p in paths)
    assert names == sorted([f"{s}.{e}" for s in ("accumulated", "per_step", "discretization")
                            for e in ("png", "pdf")] + ["summary_per_1000_steps.csv"])
    csv = [p for p in paths if p.suffix == ".csv"][0]
    lines = csv.read_text().splitlines()
    header = lines[0].split(",")
    assert header[:2] == ["step_start", "step_end"] and "N3+N7+N23_mean" in header
    assert len(lines) == 1 + 2  # 2,000 steps in blocks of 1,000
    col = header.index("N7_mean")
    r = store.load_agent(tmp_path, "N7")["reward"]
    assert float(lines[2].split(",")[col]) == float(f"{r[:, 1000:2000].mean():.6g}")
    for p in [p for p in paths if p.suffix != ".csv"]:
        head = p.read_bytes()[:8]
        assert p.stat().st_size > 5000
        assert head.startswith(b"\x89PNG") or head.startswith(b"%PDF")


def test_per_step_legend_covers_no_curve():
    """Every agent's curve in every corner (N10 crossing the upper left): the legend sits outside the axes."""
    from experiments.analysis.report import AgentData

    t = np.arange(20_000)
    data = {}
    for k, name in enumerate(("brownian", "N10", "N30", "N50", "N70", "N90")):
        p = 0.002 + 0.01 * k * (1 - np.exp(-t / (1000 + 2000 * k)))  # curves through the whole box
        rng = np.random.Generator(np.random.PCG64(k))
        data[name] = AgentData(name, (rng.random((2, t.size)) < p).astype(np.int8), "synthetic")
    fig = plots.per_step_figure(data, window=500)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    legends = fig.legends + [a.get_legend() for a in fig.axes if a.get_legend()]
    assert len(legends) == 1 and len(legends[0].get_texts()) == 6
    assert not legends[0].get_window_extent(renderer).overlaps(ax.get_window_extent(renderer))
    plots._pyplot().close(fig)


def test_no_two_curves_share_a_colour_and_per_step_curves_have_bands():
    from experiments.analysis.report import AgentData

    names = ["O7", "N10", "O11v5", "N7v3+N10v3", "N3", "N7v3+O11v5", "N7v3+O11v5 (w 0.2)"]
    colours = plots.figure_colours(names)
    assert len(set(colours.values())) == len(names)
    assert colours["O7"] == plots._COLOURS["O7"]  # the first keeps its stable colour
    rng = np.random.Generator(np.random.PCG64(2))
    r = (rng.random((5, 4000)) < 0.05).astype(np.int8)
    t, y = plots.per_step_curve(r, 500)
    lo, hi = plots.per_step_band(r, 500, t)
    assert np.allclose((lo + hi) / 2, y) and np.all(hi > lo)
    data = {n: AgentData(n, r, "synthetic") for n in names[:3]}
    fig = plots.per_step_figure(data, window=1000, early=2000)
    main, first = fig.axes[:2]
    assert len(main.collections) >= 3 and len(first.collections) >= 3  # the bands
    assert first.get_xlim() == (0, 2000) and min(first.lines[0].get_xdata()) < 2000
    plots._pyplot().close(fig)


def test_plot_a_chosen_set_of_agents_from_several_directories(tmp_path):
    from experiments.cli import main

    rng = np.random.Generator(np.random.PCG64(3))
    for d, agents in (("a", ("N3", "N7")), ("b", ("O11",))):
        store.prepare_dir(tmp_path / d, ExperimentConfig(name="modalities", agents=agents, runs=2,
                                                         steps=3000))
        for a in agents:
            for i in range(2):
                store.write_run(tmp_path / d, a, i, reward=(rng.random(3000) < 0.02).astype(np.int8),
                                good=0, bad=0, resets=0, seed=run_seed(0, a, i), seconds=0.0)
    figs = tmp_path / "figs"
    assert main(["plot", str(tmp_path / "a"), str(tmp_path / "b"), "--agents", "O11,N7",
                 "--figures", str(figs), "--stem", "x_", "--window", "500"]) == 0
    assert sorted(p.name for p in figs.iterdir()) == sorted(
        ["x_accumulated.png", "x_accumulated.pdf", "x_per_step.png", "x_per_step.pdf",
         "x_summary_per_1000_steps.csv"])
    assert "O11_mean" in (figs / "x_summary_per_1000_steps.csv").read_text().splitlines()[0]
    assert main(["plot", str(tmp_path / "a"), "--agents", "N9", "--figures", str(figs)]) == 2
