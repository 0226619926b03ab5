"""The repository's own documents: what they cite exists in the repository, and examples say what the code does."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SOURCES = [p for d in ("horde", "envs", "experiments", "tests") for p in (ROOT / d).rglob("*.py")]


def test_nothing_cites_files_outside_the_repository():
    outside = "../" + "shared"  # spelt apart, so that this file passes its own test
    for p in DOCS + SOURCES:
        assert outside not in p.read_text(encoding="utf-8"), p


def test_relative_links_of_the_docs_resolve():
    for p in DOCS:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", p.read_text(encoding="utf-8")):
            if "://" in target:
                continue
            assert (p.parent / target).exists(), f"{p.name} links to missing {target}"


def test_method_and_rules_are_in_the_repository_and_cited():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for doc in ("docs/method.md", "docs/waterworld-rules.md"):
        assert (ROOT / doc).stat().st_size > 3000 and f"]({doc})" in readme
    core = (ROOT / "envs" / "waterworld" / "core.py").read_text(encoding="utf-8")
    assert "docs/waterworld-rules.md" in core


def test_readme_learner_example_names_the_same_learner():
    from horde.nres import MapSet

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r'--learner "(N\d+\[\d+,\d+\])"\s+# or (learner_\d+)', readme)
    assert m, "README's inspect example is gone"
    assert MapSet((3, 7, 23), (226.0, 226.0)).learner_name(m.group(1)) == m.group(2)


def test_readme_says_how_learners_are_paid_and_lists_the_pettingzoo_command():
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").replace("#", " ").split())
    assert "when the body enters its cell" not in readme  # it is paid while it stays, too
    assert "paid 1.0 on every step its cell holds the body after the move" in readme
    for words in ("horde pettingzoo", "--check", "--bench", "--agents none"):
        assert words in readme


def test_rules_give_ples_recorded_counts_and_its_commit():
    from envs.waterworld import fidelity

    rules = (ROOT / "docs" / "waterworld-rules.md").read_text(encoding="utf-8")
    assert fidelity.PLE_COMMIT[:7] in rules
    for (width, fps), ref in fidelity.PLE_RANDOM_THRUSTS.items():
        assert f"{width} × {width}, {fps:g} fps" in rules, (width, fps)
        for key in fidelity.COUNTS:
            mean, se = ref[key]
            assert f"{mean:.2f} ± {se:.2f}" in rules, (width, fps, key)


def _flat(path: Path) -> str:
    return " ".join(path.read_text(encoding="utf-8").split())


def test_reproduction_credits_the_paper_only_with_what_it_states():
    # method.md lists termination and tie-breaking among the choices made where the paper is
    # silent, so the setting table must not give "paper" as their source.
    rows = [line.split("|")[1:-1] for line in (ROOT / "docs" / "reproduction.md").read_text(
        encoding="utf-8").splitlines() if line.startswith("| ")]
    table = {r[0].strip(): r[-1].strip() for r in rows if len(r) == 3}
    assert "paper is silent" in table["termination"] and "paper is silent" in table["ties, exploration"]
    for what, src in table.items():
        assert not (src.startswith("paper") and re.search(r"terminat|tie", what)), what
    assert "termination" not in table["learners"] and "tie" not in table["arbiter"]
    method = _flat(ROOT / "docs" / "method.md")
    assert "where the paper is silent" in method and "termination on" in method


def test_reproduction_time_is_the_same_in_readme_and_reproduction():
    readme, repro = _flat(ROOT / "README.md"), _flat(ROOT / "docs" / "reproduction.md")
    full = re.search(r"Without `--quick` it runs 100 runs per agent, in about (\d+) minutes", readme)
    own = re.search(r"Reproduce everything on a 2-core laptop \(about (\d+) minutes", repro)
    assert full and own and full.group(1) == own.group(1)


def test_the_readme_says_which_seed_chose_and_which_reports():
    readme = _flat(ROOT / "README.md")
    assert "selection seed (`--seed 1`)" in readme and "evaluation seed (`--seed 0`)" in readme


def test_the_kept_sb3_run_files_give_the_numbers_the_docs_quote():
    """docs/data/ holds DQN mountaincar's seed-0 run files (SB3 runs do not repeat across
    machines, so the files are the record): baselines.md's row and the README's total are theirs."""
    import numpy as np

    from experiments.analysis.baseline_report import collect
    from experiments.analysis.stats import mean_ci

    (row_of_files,) = collect([ROOT / "docs" / "data" / "dqn-mountaincar-seed0"])
    assert (row_of_files.agent, row_of_files.setting) == ("dqn", "mountaincar")
    totals = row_of_files.totals
    assert len(totals) == 20  # the protocol's count, fixed before any run was made
    assert np.all(np.isfinite(totals))
    m, lo, hi = mean_ci(totals)
    row = f"| dqn | mountaincar | 20 | {m:.1f} [{lo:.1f}, {hi:.1f}] |"
    assert row in (ROOT / "docs" / "baselines.md").read_text(encoding="utf-8"), row
    assert f"{m:.1f} [{lo:.1f}, {hi:.1f}], 20 runs" in (ROOT / "README.md").read_text(
        encoding="utf-8")


def test_the_kept_minigrid_run_files_give_the_numbers_environments_md_quotes():
    """docs/data/minigrid/ holds the run files of environments.md's MiniGrid tables (PPO runs do
    not repeat across machines, so the files are the record): its headline numbers are theirs."""
    import numpy as np

    from experiments.analysis.stats import diff_ci, mean_ci
    from experiments.episodes import load_agent_episodes, steps_to_success, window_rates

    data = ROOT / "docs" / "data" / "minigrid"
    text = (ROOT / "docs" / "environments.md").read_text(encoding="utf-8")

    def ci(x):
        return "%.3f [%.3f, %.3f]" % mean_ci(x)

    def runs(d, agent):
        got, missing = load_agent_episodes(data / d, agent)
        assert len(got) == 5 and not missing, (d, agent)
        return got

    e5 = {a: runs("minigrid-empty5", a) for a in ("N5h4", "random", "oracle", "ppo", "ppo-full")}
    last_return = [window_rates(r)[1][-1] for r in e5["ppo"]]
    assert f"is {ci(last_return)} against RL Zoo's 0.968" in text
    greedy = {a: [float(np.mean(r["eval_return"])) for r in rs] for a, rs in e5.items()}
    assert ci(greedy["ppo"]) in text and ci(greedy["N5h4"]) in text
    assert ("%.3f [%.3f, %.3f]" % diff_ci(greedy["N5h4"], greedy["ppo"])).replace("-", "−") in text
    e16 = runs("minigrid-empty16-100k", "ppo")
    reached = [steps_to_success(r, 0.95) for r in e16]
    assert [t for t, ok in reached] == [10_000, 20_000, 20_000, 80_000, 100_000]
    assert [ok for t, ok in reached] == [True, True, True, True, False]
    assert "| 10,000, 20,000, 20,000, 80,000, never |" in text
    full = runs("minigrid-empty16-100k", "ppo-full")  # the whole grid: every run reaches 0.95
    reached = [steps_to_success(r, 0.95) for r in full]
    assert all(ok for t, ok in reached)
    # each beside ppo's cell of the same row, which pins the row to Empty-16x16's table
    assert "| 10,000, 20,000, 20,000, 80,000, never | " \
        + ", ".join(f"{int(t):,}" for t, ok in reached) + " |" in text
    greedy_ppo, greedy_full = ([float(np.mean(r["eval_return"])) for r in rs] for rs in (e16, full))
    assert f"| {ci(greedy_ppo)} | {ci(greedy_full)} |".replace("-", "−") in text


FOURROOMS_PPO_RUNS = 4
"""PPO runs of FourRooms kept in docs/data/minigrid (a run is about 70 minutes of CPU here)."""
FOURROOMS_PPO_FULL_RUNS = 3
"""`ppo-full` runs of FourRooms kept there (about 80 minutes of CPU a run)."""


def test_the_kept_fourrooms_run_files_give_environments_md_s_table_and_goal_verdict():
    """FourRooms at the preset's 1,000,000 steps: the table's rows and the goal's verdict (RL
    Zoo's 0.573, met only when the interval's lower end clears it) are those of the kept runs."""
    import numpy as np

    from experiments.analysis.stats import NOT_MET, diff_ci, goal_verdict, mean_ci
    from experiments.episodes import load_agent_episodes, window_rates

    data = ROOT / "docs" / "data" / "minigrid"
    text = (ROOT / "docs" / "environments.md").read_text(encoding="utf-8")

    def ci(x):
        return ("%.3f [%.3f, %.3f]" % mean_ci(x)).replace("-", "−")

    def dci(a, b):
        return ("%.3f [%.3f, %.3f]" % diff_ci(a, b)).replace("-", "−")

    def runs(d, agent, n, steps):
        got, missing = load_agent_episodes(data / d, agent)
        assert len(got) == n and not missing, (d, agent, len(got))
        assert all(int(r["steps"]) == steps for r in got), (d, agent)
        return got

    fr = {a: runs("minigrid-fourrooms", a, n, 1_000_000)
          for a, n in (("N19h4", 5), ("random", 5), ("ppo", FOURROOMS_PPO_RUNS),
                       ("ppo-full", FOURROOMS_PPO_FULL_RUNS))}
    fr["oracle"] = runs("minigrid-fourrooms-100k", "oracle", 5, 100_000)
    order = ("N19h4", "random", "oracle", "ppo", "ppo-full")
    last = {a: [window_rates(r)[1][-1] for r in rs] for a, rs in fr.items()}
    greedy = {a: [float(np.mean(r["eval_return"])) for r in rs] for a, rs in fr.items()}
    assert "| mean return, last 10,000 steps | " + " | ".join(ci(last[a]) for a in order) + " |" \
        in text
    assert "| greedy evaluation: mean return | " + " | ".join(ci(greedy[a]) for a in order) \
        + " |" in text
    per100k = [window_rates(r, 100_000)[1] for r in fr["N19h4"]]
    gain = [w[-1] - w[0] for w in per100k]
    assert f"above that of the first by {ci(gain)} (paired over runs)" in text
    m, lo, hi = mean_ci(greedy["N19h4"])
    assert goal_verdict(lo, hi, 0.573) == NOT_MET
    assert f"a greedy evaluation return of {m:.3f} [{lo:.3f}, {hi:.3f}]" in text
    assert f"horde − ceiling: {dci(greedy['N19h4'], greedy['oracle'])}" in text
    # PPO's own verdict against RL Zoo's figure, and the comparison of equal information
    flat = " ".join(text.split())  # the bullets' line breaks and indents as single spaces
    _, lo, hi = mean_ci(last["ppo"])
    assert goal_verdict(lo, hi, 0.573) == NOT_MET
    assert f"its return over the last 10,000 steps, {ci(last['ppo'])}, the measure RL Zoo" in flat
    assert f"`ppo-full`, greedy return, {dci(greedy['N19h4'], greedy['ppo-full'])}" in flat
    last100k = {a: [window_rates(r, 100_000)[1][-1] for r in fr[a]] for a in ("ppo-full", "random")}
    assert (f"`ppo-full` − random {dci(last100k['ppo-full'], last100k['random'])}, "
            f"{FOURROOMS_PPO_FULL_RUNS} runs") in flat
