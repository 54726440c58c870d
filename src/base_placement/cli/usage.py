"""Command-line usage checks shared by every command, present and future.

:func:`harden` walks the Click command tree that Typer builds and checks every parameter's
parsed value, whatever command declared it:

* floats (plain, ranges and inside tuples) must be finite: ``nan``, ``inf`` and ``1e400`` are
  refused by Click with the flag's name;
* integers must fit in int64 (NumPy's and the simulator's integers), and a parameter named
  ``seed`` (or ``*_seed``) must be in ``0..SEED_MAX``, the range every seeded library here accepts;
* paths must not hold NUL bytes;
* plain path and string values are coerced without pydantic (:mod:`base_placement.cli.coercion`).

:func:`usage_message` turns a Click usage error (bad value, missing or unknown option, wrong
number of values) into one line naming the flag, with a pointer to the command's ``--help``.
A command registered on the Typer app in :mod:`base_placement.cli.main` inherits all of this.
"""

from __future__ import annotations

import contextlib
import math
import re
import types
from collections.abc import Iterator
from pathlib import PurePath
from typing import Any

from typer._click import exceptions as click_errors  # Typer >= 0.25 vendors its own Click

from base_placement.cli.coercion import plain_coercion
from base_placement.core.errors import BasePlacementError

SEED_MAX = 2**32 - 1
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1
UsageError = click_errors.UsageError


def _problem(value: Any, seed: bool) -> str | None:
    """What is wrong with a parsed parameter value (recursing into tuples), or None."""
    if isinstance(value, (tuple, list)):
        return next((p for p in (_problem(v, seed) for v in value) if p), None)
    if isinstance(value, bool):
        return None
    if isinstance(value, float) and not math.isfinite(value):
        return f"{value} is not a finite number"
    if isinstance(value, int):
        if seed and not 0 <= value <= SEED_MAX:
            return f"{value} is not a seed: seeds are integers in 0..{SEED_MAX}"
        if not INT64_MIN <= value <= INT64_MAX:
            return f"{value} does not fit in 64 bits"
    if isinstance(value, (str, PurePath)) and "\x00" in str(value):
        return f"{str(value)!r} holds a NUL byte"
    return None


def _is_seed(param: Any) -> bool:
    name = getattr(param, "name", None) or ""
    return name == "seed" or name.endswith("_seed")


def _harden_param(param: Any) -> None:
    if getattr(param, "_base_placement_hardened", False):
        return
    plain_coercion(param)  # a Path or str value without importing pydantic (cli/coercion.py)
    original = param.process_value
    seed = _is_seed(param)
    # Typer coerces every value but a bool through pydantic (about 0.2 s to import); an unset
    # --help arrives as None, which would import it for nothing on every `COMMAND --help`
    unset_flag = bool(getattr(param, "is_flag", False)) and not getattr(param, "expose_value", True)

    def process_value(self: Any, ctx: Any, value: Any) -> Any:
        if value is None and unset_flag:  # an unset --help: a bool, so Typer skips its coercion
            value = False
        value = original(ctx, value)
        problem = _problem(value, seed)
        if problem:
            raise click_errors.BadParameter(problem, ctx=ctx, param=self)
        return value

    param.process_value = types.MethodType(process_value, param)
    param._base_placement_hardened = True


def _harden_help(command: Any) -> None:
    """Harden the ``--help`` option too: Click makes it on first use, outside ``params``."""
    original = command.get_help_option

    def get_help_option(self: Any, ctx: Any) -> Any:
        option = original(ctx)
        if option is not None:
            _harden_param(option)
        return option

    command.get_help_option = types.MethodType(get_help_option, command)


def harden(command: Any) -> Any:
    """Add the checks above to every parameter of ``command`` and its subcommands, in place."""
    for param in command.params:
        _harden_param(param)
    _harden_help(command)
    for sub in (getattr(command, "commands", None) or {}).values():
        harden(sub)
    return command


#: Options whose value may be left out (``--live`` alone serves on Foxglove's default port):
#: Typer has no optional option values, so :func:`fill_optional_values` supplies the default.
OPTIONAL_VALUES = {"--live": "8765"}


def fill_optional_values(argv: list[str]) -> list[str]:
    """``argv`` with the default value after each :data:`OPTIONAL_VALUES` option given without
    one (last, or followed by another option); everything after ``--`` is left alone."""
    out: list[str] = []
    for i, token in enumerate(argv):
        out.append(token)
        if token == "--":
            return out + list(argv[i + 1:])
        if token in OPTIONAL_VALUES and (i + 1 == len(argv) or argv[i + 1].startswith("-")):
            out.append(OPTIONAL_VALUES[token])
    return out


def usage_message(exc: click_errors.UsageError) -> str:
    """One line for a Click usage error: the message and where to read the command's help."""
    lines = [line.strip() for line in exc.format_message().splitlines() if line.strip()]
    message = "; ".join(lines) or "invalid usage"
    ctx = exc.ctx
    if ctx is not None:
        message += f" (see '{ctx.command_path} --help')"
    return message


@contextlib.contextmanager
def flag_names(names: dict[str, str]) -> Iterator[None]:
    """Prefix a :class:`BasePlacementError` raised inside with the flag it is about.

    ``names`` maps the words a library message uses (``"jitter"``, ``"localization_noise"``) to
    flags (``"--jitter"``); the first such word in the message picks the flag.
    """
    try:
        yield
    except BasePlacementError as exc:
        message = str(exc)
        flag = next((names[w] for w in re.findall(r"[A-Za-z_]+", message) if w in names), None)
        if flag is None or message.startswith("-"):
            raise
        raise type(exc)(f"{flag}: {message}") from None
