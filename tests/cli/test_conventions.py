"""One convention per kind of value in every command, help and tables that show every name and
value whole at 80 columns and in a pipe, and the planner's defaults shown in ``plan --help``."""

from __future__ import annotations

import io
import json
import math
import re

import pytest
from rich.table import Table

from base_placement.cli.main import command, main
from base_placement.cli.options import PLANNER_DEFAULTS
from base_placement.cli.output import TableConsole, plain_table
from base_placement.cli.usage import UsageError, split_multi_values

SCENE = ["--map", "examples/dining_room/map.yaml", "--cloud", "examples/dining_room/cloud.ply"]


def _commands(cmd, path="base-placement"):
    yield path, cmd
    for name, sub in (getattr(cmd, "commands", None) or {}).items():
        yield from _commands(sub, f"{path} {name}")


def _help(argv, capsys, monkeypatch) -> str:
    monkeypatch.setenv("COLUMNS", "80")
    assert main([*argv, "--help"]) == 0
    return capsys.readouterr().out


def test_plan_help_shows_every_option_whole_at_80_columns(capsys, monkeypatch):
    text = _help(["plan"], capsys, monkeypatch)
    plan = command().commands["plan"]
    assert "…" not in text and all(len(line) <= 80 for line in text.splitlines())
    for param in plan.params:
        for name in (*param.opts, *param.secondary_opts):
            if name.startswith("--"):
                assert re.search(rf"(^|\s){re.escape(name)}(\s|$)", text), name
    assert "--object X Y Z" in text and "--robot-pose X Y YAW" in text and "--object-size W H" in text
    assert not re.search(r"--json <bool>|--json\s+\S*bool", text)


@pytest.mark.parametrize("key", ["d_min", "d_max", "robot_radius", "k_obs", "reach_step", "floor_clearance"])
def test_plan_help_shows_the_planner_defaults(key, capsys, monkeypatch):
    text = " ".join(_help(["plan"], capsys, monkeypatch).split())
    assert f"[default: {PLANNER_DEFAULTS[key]}]" in text


def test_the_defaults_shown_are_the_planners_and_the_default_robots():
    from base_placement.core.params import PlannerParams
    from base_placement.robots import load_robot

    values = {**PlannerParams().as_dict(), **load_robot("hsr", "--robot").planner_values()}
    numbers = {k: v for k, v in PLANNER_DEFAULTS.items() if re.fullmatch(r"[-\d.]+( \(.*\))?", v)}
    assert len(numbers) >= 8
    for key, shown in numbers.items():
        assert float(shown.split()[0]) == pytest.approx(values[key]), key
    params = PlannerParams(**{k: values[k] for k in ("robot_radius", "d_min")})
    assert params.angle_step == pytest.approx(2 * math.asin(params.robot_radius / (2 * params.d_min)))
    assert PLANNER_DEFAULTS["angle_step"] == "2 asin(r_r / 2 d_min)"


def test_every_json_option_is_a_plain_flag():
    found = 0
    for path, cmd in _commands(command()):
        for param in cmd.params:
            if "--json" in getattr(param, "opts", ()):
                found += 1
                assert param.is_flag, path
    assert found >= 8


def test_every_multi_value_option_names_its_values():
    for path, cmd in _commands(command()):
        for param in cmd.params:
            if getattr(param, "param_type_name", "") == "option" and param.nargs > 1:
                assert param.metavar and len(param.metavar.split()) == param.nargs, (path, param.name)


def test_a_point_is_typed_as_words_or_as_one_comma_separated_word():
    plan = command().commands["plan"]
    spaced = ["--object", "0.2", "-0.2", "0.8", "--object-size", "0.05", "0.1"]
    assert split_multi_values(plan, ["--object", "0.2,-0.2,0.8", "--object-size", "0.05,0.1"]) == spaced
    assert split_multi_values(plan, ["--object=0.2,-0.2,0.8", "--object-size", "0.05", "0.1"]) == spaced
    assert split_multi_values(plan, spaced) == spaced


def test_a_cell_is_typed_either_way(capsys):
    demo = command().commands["demo"]
    assert split_multi_values(demo, ["--cell", "0,3"]) == ["--cell", "0", "3"]
    assert split_multi_values(demo, ["--cell", "0", "3", "--json"]) == ["--cell", "0", "3", "--json"]


def test_too_few_values_name_the_word_read_in_their_place(capsys):
    argv = ["plan", *SCENE, "--object", "0.2", "-0.2", "--object-size", "0.05", "0.1"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--object needs 3 values (X Y Z, or X,Y,Z) but got 2 (0.2 -0.2)" in err
    assert "'--object-size' was read as the third" in err


def test_help_answers_even_after_an_unfinished_point(capsys):
    assert main(["plan", "--object", "0.2", "--help"]) == 0
    assert "--object X Y Z" in capsys.readouterr().out


def test_a_comma_word_with_the_wrong_count_is_refused():
    with pytest.raises(UsageError, match=r"--object needs 3 values .* '0.2,0.3' has 2"):
        split_multi_values(command().commands["plan"], ["--object", "0.2,0.3"])


def test_plan_takes_the_reach_step(capsys):
    base = ["plan", *SCENE, "--object", "0.2,-0.2,0.79", "--object-size", "0.05,0.1", "--json"]
    tries = []
    for step in ("0.02", "0.05"):
        assert main([*base, "--reach-step", step]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert doc["params"]["reach_step"] == float(step)
        tries.append(sum(len(d["tries"]) for d in doc["directions"]))
    assert tries[0] > tries[1]


def _table() -> Table:
    table = Table(title="objects")
    for col in ("id", "x (m)", "y (m)", "footprint", "bbox u0 v0 u1 v1"):
        table.add_column(col, justify="right")
    table.add_row("0", "-0.201", "-0.199", "circle 6.4", "236 213 256 245")
    table.add_row("12", "10.500", "-3.000", "14.0 x 5.1 @ 30", "1 2 3 4")
    return table


def test_a_table_in_a_pipe_shows_every_value_whole():
    buffer = io.StringIO()
    TableConsole(file=buffer, width=40, force_terminal=False).print(_table())
    text = buffer.getvalue()
    for value in ("-0.201", "-0.199", "circle 6.4", "236 213 256 245", "14.0 x 5.1 @ 30", "bbox u0 v0 u1 v1"):
        assert value in text
    assert "…" not in text
    assert plain_table(_table()).splitlines()[0] == "objects"


def test_a_table_on_a_wide_terminal_is_drawn_by_rich():
    buffer = io.StringIO()
    TableConsole(file=buffer, width=200, force_terminal=True, color_system=None).print(_table())
    assert "┃" in buffer.getvalue() and "circle 6.4" in buffer.getvalue()


@pytest.mark.parametrize("sub", ["perception", "depth-noise"])
def test_recorded_frames_that_are_not_there_say_where_they_come_from(sub, tmp_path, capsys):
    assert main(["eval", sub, "--frames", str(tmp_path / "shared" / "data" / "rgbd")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such folder" in err and "shared/data/rgbd/ beside the checkout" in err


def test_a_table_wider_than_the_terminal_is_laid_out_plain():
    buffer = io.StringIO()
    TableConsole(file=buffer, width=40, force_terminal=True, color_system=None).print(_table())
    text = buffer.getvalue()
    assert "┃" not in text and "…" not in text and "14.0 x 5.1 @ 30" in text
