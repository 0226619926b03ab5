"""`horde bench`: which rows a choice of options times (the timings themselves are stubbed)."""
import pytest

from experiments.jobs import bench
from experiments.cli import main


@pytest.fixture
def timed(monkeypatch):
    calls = []
    monkeypatch.setattr(bench, "bench_game", lambda steps=0: calls.append("game") or bench.record("game", 1, 1))
    monkeypatch.setattr(bench, "bench_game_env",
                        lambda steps=0: calls.append("game:env.step") or bench.record("game:env.step", 1, 1))
    monkeypatch.setattr(bench, "bench_pettingzoo_door",
                        lambda steps=None: calls.append("pettingzoo") or bench.record("N3+N7+N23:pettingzoo", 1, 1))
    monkeypatch.setattr(bench, "bench_agent_in_child",
                        lambda name, steps=0: calls.append(name) or bench.record(name, 1, 1))
    return calls


@pytest.mark.parametrize("argv, rows", [
    ([], ["game", "game:env.step", "pettingzoo", *bench.DEFAULT_AGENTS]),
    (["--agents", "N7"], ["game", "game:env.step", "pettingzoo", "N7"]),  # --agents keeps the door rows
    (["--agents", "none"], ["game", "game:env.step", "pettingzoo"]),  # the doors alone, no 1 GB N90
    (["--agents", "N7,N23", "--no-game"], ["N7", "N23"]),
])
def test_rows_chosen_by_the_options(timed, capsys, argv, rows):
    assert main(["bench", "--json", *argv]) == 0
    assert timed == rows


@pytest.mark.parametrize("argv, message", [
    (["--agents", "none", "--no-game"], "nothing to time"),
    (["--agents", "Q7"], "Q7"),
    (["--agents", ","], "give 'none'"),
])
def test_bad_choices_are_one_line_before_any_timing(timed, capsys, argv, message):
    assert main(["bench", *argv]) == 2
    assert message in capsys.readouterr().err and timed == []
