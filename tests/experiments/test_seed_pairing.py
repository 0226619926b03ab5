"""The shared-boards measurement: run()'s experimental game_seed leaves the default alone."""
import numpy as np

from envs.waterworld import GameParams
from experiments.jobs import seed_pairing
from experiments.jobs.run import run


def test_game_seed_is_the_run_seed_by_default_and_separates_game_from_agent():
    p = GameParams()
    base = run(p, "N7", 3000, 12345).reward
    assert np.array_equal(run(p, "N7", 3000, 12345, game_seed=12345).reward, base)  # same stream: same run
    assert not np.array_equal(run(p, "N7", 3000, 12345, game_seed=7).reward, base)  # another game
    # Brownian motion with one game stream and two agent streams: different thrusts, different rewards
    a = run(p, "brownian", 3000, 1, game_seed=99).reward
    b = run(p, "brownian", 3000, 2, game_seed=99).reward
    assert not np.array_equal(a, b)


def test_shared_game_seed_depends_on_the_run_not_the_agent():
    s = {seed_pairing.shared_game_seed(0, i) for i in range(50)}
    assert len(s) == 50 and all(0 <= x < 2 ** 63 for x in s)
    assert seed_pairing.shared_game_seed(0, 3) != seed_pairing.shared_game_seed(1, 3)


def test_measure_reports_both_schemes(capsys):
    res = seed_pairing.measure("brownian", "N7", runs=4, steps=500)
    for key in ("today", "shared"):
        r = res[key]
        assert len(r["unpaired_ci"]) == 2 and -1 <= r["corr"] <= 1
    assert "narrower by" in seed_pairing.report(res)


def test_bad_arguments_are_one_line(capsys):
    import pytest

    with pytest.raises(SystemExit):
        seed_pairing.main(["--agents", "N7", "--runs", "3"])
    assert "give exactly two agents" in capsys.readouterr().err
