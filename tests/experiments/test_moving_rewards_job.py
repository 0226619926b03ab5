"""`horde run moving-rewards`: the preset's grid as one sweep, read by `horde report` as claim 6."""
import json
import re

import numpy as np

from experiments.cli import main
from experiments.analysis.report import load_results


def test_moving_rewards_job_small(ray_session, tmp_path, capsys):
    out = tmp_path / "mr"
    rc = main(["run", "moving-rewards", "--runs", "2", "--steps", "2400", "--agents", "N7",
               "--set", "swap_rewards_at=1200", "--out", str(out), "--no-progress", "--workers", "2"])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "claim 6: " in text and (out / "moving-rewards.png").stat().st_size > 0
    # the screen: no empty "Definitions:", a recovery table, every test row verdict first
    assert "Definitions:" not in text and "recovery after the swap" in text
    lines = text.splitlines()
    table = lines[lines.index(next(ln for ln in lines if ln.startswith("recovery after"))) + 1:][:2]
    assert table[0].split() == ["agent", "static", "oracle", "learned"] and table[1].split()[0] == "N7"
    start = lines.index("tests of the claim (verdict, test: estimate [95% CI] in steps):")
    tests = [ln for ln in lines[start + 1:] if ln.startswith("  ")]
    assert tests and all(re.match(r"  (holds|does not hold|inconclusive) +recovery of ", ln) for ln in tests)
    assert (out / "report.md").read_text().startswith("# neoRL") and (out / "report.json").is_file()
    # `horde plot` of the sweep draws its figure (it printed nothing before)
    (out / "moving-rewards.png").unlink()
    assert main(["plot", str(out)]) == 0
    assert capsys.readouterr().out.split() == [str(out / "moving-rewards.png")]
    assert (out / "moving-rewards.png").stat().st_size > 0
    points = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert points == [f"priorities={p},swap_rewards_at={s}" for p in ("learned", "oracle", "static")
                      for s in ("1200", "None")]
    data = load_results([out])
    assert set(data) == {f"N7 ({p}{c})" for p in ("static", "oracle", "learned") for c in ("", ", control")}
    sw, ctl = data["N7 (learned)"], data["N7 (learned, control)"]
    assert sw.swap_rewards_at == 1200 and ctl.swap_rewards_at is None
    assert np.array_equal(sw.reward[:, :1200], ctl.reward[:, :1200])  # common random numbers
    assert np.array_equal(data["N7 (static, control)"].reward, data["N7 (oracle, control)"].reward)
    assert main(["report", str(out), "--format", "json", "-o", str(tmp_path / "r.json")]) == 0
    c6 = json.loads((tmp_path / "r.json").read_text())["claims"][5]
    assert c6["claim"] == 6 and c6["tests"] and "missing" not in c6["verdict"]
    assert any("pending" in t["test"] for t in c6["tests"])  # no mono baseline in this run


def test_moving_rewards_refuses_priorities_and_a_swap_outside_the_run(tmp_path, capsys):
    assert main(["run", "moving-rewards", "--set", "priorities=learned", "--out", str(tmp_path / "a")]) == 2
    assert "every priorities mode" in capsys.readouterr().err
    assert main(["run", "moving-rewards", "--steps", "1000", "--out", str(tmp_path / "b")]) == 2
    assert "swap_rewards_at=75000 with steps=1000: the swap would never happen" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_learner_without_priorities_runs_once_per_swap_setting(ray_session, tmp_path, capsys):
    """mono-N7 has no priorities: it runs at priorities=static only, and claim 6 compares N7 with it."""
    out = tmp_path / "mr"
    rc = main(["run", "moving-rewards", "--runs", "2", "--steps", "2400", "--agents", "N7,mono-N7",
               "--set", "swap_rewards_at=1200", "--out", str(out), "--no-progress", "--workers", "2"])
    text = capsys.readouterr().out
    assert rc == 0, text
    for p in ("static", "oracle", "learned"):
        for s in ("1200", "None"):
            have = sorted(d.name for d in (out / f"priorities={p},swap_rewards_at={s}").iterdir() if d.is_dir())
            assert have == (["N7", "mono-N7"] if p == "static" else ["N7"]), (p, s, have)
    data = load_results([out])
    assert {"mono-N7 (static)", "mono-N7 (static, control)"} <= set(data)
    assert not any(n.startswith("mono-N7 (oracle") or n.startswith("mono-N7 (learned") for n in data)
    mono, ctl = data["mono-N7 (static)"], data["mono-N7 (static, control)"]
    assert np.array_equal(mono.reward[:, :1200], ctl.reward[:, :1200])  # same seeds up to the swap
    assert main(["report", str(out), "--format", "json", "-o", str(tmp_path / "r.json")]) == 0
    c6 = json.loads((tmp_path / "r.json").read_text())["claims"][5]
    names = [t["test"] for t in c6["tests"]]
    assert any(t.startswith("recovery of N7 (learned) <= 1/10 of mono-N7") for t in names), names
    assert not any(t.startswith("recovery of mono-N7") for t in names)  # a baseline, not a claim's agent
    assert not any("pending" in t for t in names)
