"""cli.coercion: plain Path and str values are coerced without pydantic, as Typer coerces them."""

from __future__ import annotations

from pathlib import Path

import typer
from typer._click import exceptions as click_errors

from base_placement.cli.coercion import plain_coercion
from base_placement.cli.usage import harden


def _command(seen: dict):
    app = typer.Typer(add_completion=False)

    @app.command()
    def run(out: Path = typer.Option(..., "--out"), name: str = typer.Option("x", "--name"),
            existing: Path | None = typer.Option(None, "--existing", exists=True, dir_okay=False),
            count: int = typer.Option(1, "--count", min=0)) -> None:
        seen.update(out=out, name=name, existing=existing, count=count)

    return harden(typer.main.get_command(app))


def test_values_are_typers(tmp_path):
    seen: dict = {}
    (tmp_path / "f.txt").write_text("x")
    _command(seen).main(["--out", "a/b.png", "--name", "n", "--existing", str(tmp_path / "f.txt"), "--count", "3"],
                        standalone_mode=False)
    assert seen == {"out": Path("a/b.png"), "name": "n", "existing": tmp_path / "f.txt", "count": 3}
    assert type(seen["out"]) is type(Path("x"))


def test_typers_path_checks_and_messages_stay(tmp_path):
    cmd = _command({})
    for argv, words in ((["--existing", str(tmp_path / "missing")], "does not exist"),
                        (["--existing", str(tmp_path)], "is a directory"),
                        (["--count", "-1"], "greater than or equal to 0")):  # still pydantic's
        try:
            cmd.main(["--out", "o", *argv], standalone_mode=False)
        except click_errors.BadParameter as exc:
            assert words in exc.format_message()
        else:
            raise AssertionError(f"{argv} accepted")


def test_only_plain_paths_and_strings_are_taken_over():
    cmd = _command({})
    plain = {p.name: getattr(p, "_runtime_param", None) is not None and type(p._runtime_param).__name__ == "_PlainRuntimeParam"
             for p in cmd.params}
    assert plain == {"out": True, "name": True, "existing": True, "count": False}
    plain_coercion(object())  # anything that is not a Typer parameter is left alone
