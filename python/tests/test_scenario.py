"""Scenarios: the ways in and out, and the errors (the CLI's own)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import anytime_rmpc as ar
from conftest import run_cli


def test_builtins_round_trip_through_dict_toml_and_pickle():
    for name in ar.BUILTIN_SCENARIOS:
        s = ar.Scenario.builtin(name)
        assert ar.Scenario.from_dict(s.to_dict()) == s
        assert ar.Scenario.from_toml(s.to_toml()) == s
        assert ar.Scenario.from_toml(ar.Scenario.builtin_toml(name)) == s
        assert pickle.loads(pickle.dumps(s)) == s
        assert ar.load_scenario(name) == s
    s = ar.Scenario.builtin("paper-scaled-cost")
    assert (s.name, s.n, s.m, s.horizon, s.steps, s.alpha) == ("paper-scaled-cost", 4, 2, 50, 400, 100.0)
    assert [m["mode"] for m in s.modes] == [1, 2, 3]
    assert (s.states, s.inputs) == (["px", "py", "vx", "vy"], ["ax", "ay"])
    assert (s.state_units, s.input_units) == (["", "", "", ""], ["", ""])


def test_names_and_units_come_from_the_plant_table_and_are_checked():
    text = ar.Scenario.builtin_toml("paper").replace(
        'inputs = ["ax", "ay"]', 'inputs = ["ax", "ay"]\ninput_units = ["m/s^2", "m/s^2"]'
    )
    s = ar.Scenario.from_toml(text)
    assert s.input_units == ["m/s^2", "m/s^2"]
    bad = ar.Scenario.builtin_toml("paper").replace('inputs = ["ax", "ay"]', 'inputs = ["ax", "px"]')
    with pytest.raises(ar.ScenarioError) as info:
        ar.Scenario.from_toml(bad)
    assert info.value.field == "plant.inputs[1]" and "already the name" in info.value.reason


def test_dict_accepts_numpy_values_and_file_loading_equals_text(tmp_path):
    s = ar.Scenario.builtin("paper-scaled")
    d = s.to_dict()
    d["x0"] = np.array(d["x0"])
    d["cost"]["q"] = np.array(d["cost"]["q"])
    d["seed"] = np.int64(7)
    s7 = ar.Scenario.from_dict(d)
    assert s7.seed == 7 and np.array_equal(s7.x0, s.x0)
    assert s7 == s.replace(seed=7)
    f = tmp_path / "s.toml"
    f.write_text(s.to_toml())
    assert ar.Scenario.from_file(f) == s == ar.load_scenario(str(f)) == ar.load_scenario(f)


BAD = [
    # (replace in the paper-scaled TOML, field named in the error)
    (("eps = 0.005", "eps = -1.0"), "modes[2].eps"),
    (("seed = ", "seedling = "), None),
    (("horizon = 50", "horizon = 0"), "horizon"),
]


def _bad_text(old: str, new: str) -> str:
    text = ar.Scenario.builtin_toml("paper-scaled")
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize("edit,field", BAD)
def test_errors_are_the_cli_errors(rmpc, tmp_path, edit, field):
    text = _bad_text(*edit)
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ar.ScenarioError) as info:
        ar.Scenario.from_file(f)
    e = info.value
    assert isinstance(e, ValueError) and isinstance(e, ar.RmpcError)
    assert e.field == field and e.file == str(f)
    cli = run_cli(rmpc, "scenario", "check", str(f))
    assert cli.returncode == 1
    assert cli.stderr.strip() == f"error: {e}".strip()
    # From text and from a dict: the same message, without the file name.
    with pytest.raises(ar.ScenarioError) as from_text:
        ar.Scenario.from_toml(text)
    assert str(from_text.value) == str(e).replace(str(f), "<scenario>", 1)


def test_field_errors_from_dicts_name_the_field():
    d = ar.Scenario.builtin("paper-scaled").to_dict()
    d["modes"][2]["delay"] = 1.0  # above the period
    with pytest.raises(ar.ScenarioError, match=r"field `modes\[3\]\.delay`: 1 is outside") as info:
        ar.Scenario.from_dict(d)
    assert info.value.field == "modes[3].delay" and "outside" in info.value.reason
    d = ar.Scenario.builtin("paper-scaled").to_dict()
    d["x0"] = [0.0, 0.0]
    with pytest.raises(ar.ScenarioError, match=r"field `x0`: expected 4 entries, found 2"):
        ar.Scenario.from_dict(d)
    d["x0"] = None
    with pytest.raises(ValueError, match=r"`x0`: None has no TOML equivalent"):
        ar.Scenario.from_dict(d)
    with pytest.raises(ar.ScenarioError, match="field `steps`: must be at least 1"):
        ar.Scenario.builtin("paper-scaled").replace(steps=0)


def test_other_failures_raise_their_classes(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read"):
        ar.Scenario.from_file(tmp_path / "missing.toml")
    with pytest.raises(ar.ScenarioError, match="unknown built-in scenario `nope`"):
        ar.Scenario.builtin("nope")
    with pytest.raises(ar.ScenarioError, match="TOML parse error"):
        ar.Scenario.from_toml("name = \n")
    with pytest.raises(TypeError):
        ar.load_scenario(3.5)


def test_vector_eps_and_error_shapes_from_dicts():
    """Issue 28 item 1: ε per state (a box) and an error shape scaled by ε."""
    d = ar.Scenario.builtin("paper-scaled").to_dict()
    d["modes"][0]["eps"] = [0.001, 0.002, 0.01, 0.01]
    d["modes"][1]["error"] = {"shape": "weighted", "norm": "2", "weights": [1.0, 1.0, 2.0, 2.0]}
    s = ar.Scenario.from_dict(d)
    assert s.modes[0]["eps"] == [0.001, 0.002, 0.01, 0.01]
    assert s.modes[1]["error"] == {"shape": "weighted", "norm": "2", "weights": [1.0, 1.0, 2.0, 2.0]}
    assert ar.Scenario.from_toml(s.to_toml()) == s
    d["modes"][0]["eps"] = [0.001, 0.002, 0.01]
    with pytest.raises(
        ar.ScenarioError, match=r"field `modes\[1\]\.eps`: expected 4 entries \(one per state\), found 3"
    ) as info:
        ar.Scenario.from_dict(d)
    assert info.value.field == "modes[1].eps"
    d["modes"][0]["eps"] = [0.001, -0.002, 0.01, 0.01]
    with pytest.raises(ar.ScenarioError) as info:
        ar.Scenario.from_dict(d)
    assert info.value.field == "modes[1].eps[1]" and "outside" in info.value.reason
