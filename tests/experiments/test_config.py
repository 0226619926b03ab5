"""Config dataclasses: presets, --set parsing against declared types, TOML, validation."""
import dataclasses
import json

import pytest

from experiments import config as C


def test_presets_match_the_paper():
    s, m = C.PRESETS["single-res"], C.PRESETS["multi-res"]
    assert s.agents == ("brownian", "N10", "N30", "N50", "N70", "N90")
    assert m.agents == ("N3", "N7", "N23", "N3+N7+N23")
    for p in (s, m):
        assert (p.runs, p.steps) == (100, 150_000)
        C.validate(p)


def test_every_field_has_a_docstring():
    for cls in (C.RunConfig, C.ExperimentConfig):
        docs = C.field_docs(cls)
        missing = [f.name for f in dataclasses.fields(cls) if not docs.get(f.name)]
        assert not missing, f"{cls.__name__} fields without docstring: {missing}"
    assert "alpha (float, default 0.1)" in C.describe_fields()


def test_run_config_copies_shared_fields():
    cfg = dataclasses.replace(C.PRESETS["multi-res"], alpha=0.05, steps=10)
    rc = cfg.run_config("N7")
    assert (rc.agent, rc.alpha, rc.steps, rc.width) == ("N7", 0.05, 10, 250)
    assert {f.name for f in dataclasses.fields(C.RunConfig)} - {"agent"} <= set(C.ExperimentConfig.__dataclass_fields__)


def test_set_parses_against_types():
    got = C.parse_set(["alpha=0.05", "runs=7", "terminate=false", "agents=N3, N7", "scale=n", "steps=1_000"])
    assert got == {"alpha": 0.05, "runs": 7, "terminate": False, "agents": ("N3", "N7"), "scale": "n",
                   "steps": 1000}
    assert type(got["runs"]) is int


@pytest.mark.parametrize("item, words", [
    ("bogus=1", ["unknown config key 'bogus'", "alpha", "steps"]),
    ("runs=1.5", ["runs", "integer"]),
    ("alpha=__import__('os')", ["alpha", "number"]),
    ("terminate=maybe", ["terminate", "boolean"]),
    ("alpha", ["KEY=VALUE"]),
])
def test_bad_set_items_name_the_problem(item, words):
    with pytest.raises(ValueError) as e:
        C.parse_set([item])
    for w in words:
        assert w in str(e.value)


@pytest.mark.parametrize("over, words", [
    ({"agents": ("N7", "Q5")}, ["unknown agent 'Q5'", "brownian"]),
    ({"agents": ("N0",)}, ["unknown agent 'N0'"]),
    ({"agents": ()}, ["agents is empty"]),
    ({"agents": ("N7", "N7")}, ["twice", "N7"]),
    ({"steps": 0}, ["steps=0", ">= 1"]),
    ({"runs": 0}, ["runs=0"]),
    ({"alpha": 0.0}, ["alpha"]),
    ({"gamma": 1.5}, ["gamma"]),
    ({"scale": "log"}, ["scale", "area"]),
    ({"reward_win": 5.5}, ["reward_win", "int8"]),
    ({"num_creeps": 130}, ["127"]),
    ({"noop": True}, ["noop", "four thrusts"]),
    ({"width": 10}, ["width"]),
])
def test_validation_names_the_problem(over, words):
    with pytest.raises(ValueError) as e:
        C.validate(dataclasses.replace(C.PRESETS["multi-res"], **over))
    for w in words:
        assert w in str(e.value)


def test_build_config_precedence(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('runs = 5\nsteps = 2000\nalpha = 0.2\nagents = ["N3", "N7"]\nterminate = false\n')
    cfg = C.build_config("multi-res", f, overrides={"steps": 300, "seed": None}, set_items=["alpha=0.3"])
    assert (cfg.name, cfg.runs, cfg.steps, cfg.alpha, cfg.agents, cfg.terminate, cfg.seed) == \
        ("multi-res", 5, 300, 0.3, ("N3", "N7"), False, 0)


@pytest.mark.parametrize("text, words", [
    ("bogus = 1\n", ["unknown config key 'bogus'"]),
    ("runs = 'many'\n", ["runs", "integer"]),
    ("runs = \n", ["not valid TOML"]),
])
def test_bad_toml(tmp_path, text, words):
    f = tmp_path / "c.toml"
    f.write_text(text)
    with pytest.raises(ValueError) as e:
        C.build_config("multi-res", f)
    for w in words:
        assert w in str(e.value)


def test_unknown_preset_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="unknown experiment 'nope'.*single-res"):
        C.build_config("nope")
    with pytest.raises(ValueError, match="not found"):
        C.build_config("multi-res", tmp_path / "absent.toml")


def test_table_bytes():
    assert C.table_bytes("brownian") == 0
    assert C.table_bytes("N90") == 8100 * 8100 * 4 * 4
    assert C.table_bytes("N3+N7") == (81 + 2401) * 16
    assert C.agent_maps("N3+N7+N23") == [3, 7, 23]


def test_diff_configs_ignores_extent():
    a = C.PRESETS["multi-res"].to_dict()
    b = dataclasses.replace(C.PRESETS["multi-res"], runs=3, agents=("N7",), alpha=0.2).to_dict()
    assert C.diff_configs(a, b) == ["alpha: 0.1 -> 0.2"]


def test_defaults_match_the_game_and_agent():
    """The game/agent defaults here must equal GameParams()/AgentConfig() (docs/contracts.md)."""
    params = pytest.importorskip("envs.waterworld.params")
    gp = params.GameParams()
    rc = C.RunConfig()
    for k in C.GAME_FIELDS:
        assert getattr(gp, k) == getattr(rc, k), k
    agents = pytest.importorskip("horde.agents")
    ac = agents.AgentConfig(name="N7")
    for k in C.AGENT_FIELDS:
        assert getattr(ac, k) == getattr(rc, k), k


def test_object_vector_version_keeps_old_object_vector_results_apart(tmp_path):
    from experiments import store

    new = C.build_config("modalities").to_dict()
    assert new["object_vector_version"] == C.OBJECT_VECTOR_VERSION == 2
    old = {k: v for k, v in new.items() if k != "object_vector_version"}  # written before it
    assert C.diff_configs(old, new) == ["object_vector_version: 1 -> 2"]  # O agents: refused
    place = dict(old, agents=["N7", "N3+N7+N23"])
    assert C.diff_configs(place, dict(new, agents=["N7"])) == []  # place maps: the same runs
    with pytest.raises(ValueError, match="object_vector_version=1 cannot be run"):
        C.build_config("modalities", set_items=["object_vector_version=1"])
    (tmp_path / "manifest.json").write_text(json.dumps({"config": old}))
    assert store.manifest_config(tmp_path).object_vector_version == 1
    with pytest.raises(ValueError, match="object_vector_version: 1 -> 2"):
        store.prepare_dir(tmp_path, C.build_config("modalities"))
