"""The CLI's central checks apply to every command, including ones registered later."""

from __future__ import annotations

import pytest
import typer

from base_placement.cli import main as cli_main
from base_placement.cli.usage import flag_names, harden
from base_placement.core.errors import InvalidParameterError


@pytest.fixture()
def new_command(monkeypatch):
    """A command added the way a new feature adds one: a plain Typer function on the app."""
    seen = {}
    app = typer.Typer(add_completion=False)

    @app.command("plan")  # the real app has several commands; a second one keeps it a group
    def _unused() -> None:
        pass

    @app.command("future")
    def future(speed: float = typer.Option(1.0, "--speed"), seed: int = typer.Option(0, "--seed"),
               pose: tuple[float, float] = typer.Option((0.0, 0.0), "--pose")) -> None:
        seen.update(speed=speed, seed=seed, pose=pose)

    monkeypatch.setattr(cli_main, "app", app)
    cli_main.command.cache_clear()
    yield seen
    cli_main.command.cache_clear()


@pytest.mark.parametrize("argv, needle", [
    (["--speed", "nan"], "'--speed': nan is not a finite number"),
    (["--speed", "1e400"], "'--speed': inf is not a finite number"),
    (["--pose", "0", "-inf"], "'--pose': -inf is not a finite number"),
    (["--seed", "-1"], "'--seed': -1 is not a seed"),
    (["--seed", str(2**40)], "seeds are integers in 0..4294967295"),
    (["--speed", "fast"], "'--speed'"),
    (["--nope"], "No such option: --nope"),
    (["--pose", "1"], "--pose needs 2 values (VALUE VALUE, or VALUE,VALUE) but got 1 (1)"),
])
def test_a_new_command_inherits_the_checks(new_command, capsys, argv, needle):
    assert cli_main.main(["future", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and needle in err, err
    assert not new_command  # the command never ran


def test_valid_values_pass_unchanged(new_command):
    assert cli_main.main(["future", "--speed", "2.5", "--seed", "7", "--pose", "1", "-2"]) == 0
    assert new_command == {"speed": 2.5, "seed": 7, "pose": (1.0, -2.0)}


def test_errors_and_bugs_are_one_line(new_command, monkeypatch, capsys):
    import base_placement.cli.main as m

    def broken(*args, **kwargs):
        raise KeyError("oops")

    monkeypatch.setattr(m.command(), "main", broken)
    assert cli_main.main(["future"]) == cli_main.EXIT_INTERNAL
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error (KeyError" in err


def test_harden_is_idempotent(new_command):
    command = cli_main.command()
    harden(command)
    assert cli_main.main(["future", "--speed", "3"]) == 0 and new_command["speed"] == 3.0


def test_flag_names_prefix_the_flag():
    with pytest.raises(InvalidParameterError, match="^--jitter: jitter must be"):
        with flag_names({"jitter": "--jitter"}):
            raise InvalidParameterError("jitter must be in 0..0.075 m, got 5")
    with pytest.raises(InvalidParameterError, match="^something else$"):
        with flag_names({"jitter": "--jitter"}):
            raise InvalidParameterError("something else")
