"""Command-line usage checks shared by every command, present and future.

:func:`harden` walks the Click command tree that Typer builds and checks every parameter's
parsed value, whatever command declared it:

* floats (plain, ranges and inside tuples) must be finite: ``nan``, ``inf`` and ``1e400`` are
  refused by Click with the flag's name;
* integers must fit in int64 (NumPy's and the simulator's integers), and a parameter named
  ``seed`` (or ``*_seed``) must be in ``0..SEED_MAX``, the range every seeded library here accepts;
* paths must not hold NUL bytes;
* plain path and string values are coerced without pydantic (:mod:`base_placement.cli.coercion`).

It also gives every command one set of conventions:

* help in Click's plain layout (``--help`` at any width and in a pipe shows every option name,
  metavar and default whole; Rich's boxed table cuts them at 80 columns), flags shown without a
  value;
* a multi-value option (``--object X Y Z``, ``--cell X Y``) takes its values as separate words or
  as one comma-separated word (``--object 0.2,-0.2,0.8``, ``--cell 0,3``, ``--object=0.2,-0.2,0.8``),
  and given too few values it says how many it needs and which word it would have read instead
  (:func:`split_multi_values`).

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


def _is_option_word(token: str, names: set[str]) -> bool:
    """Whether ``token`` on a command line is an option name rather than a value (``-0.2`` is a
    value; ``--object-size`` and ``--object-size=0.1`` are names)."""
    name = token.split("=", 1)[0]
    if name in names:
        return True
    if not token.startswith("--") or len(token) < 3:
        return False
    try:
        float(token)
    except ValueError:
        return True
    return False


def _values_word(param: Any) -> str:
    """``X Y Z, or X,Y,Z``: how to type a multi-value option's values."""
    spaced = param.metavar or " ".join(["VALUE"] * param.nargs)
    return f"{spaced}, or {spaced.replace(' ', ',')}"


_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth")


def split_multi_values(command: Any, args: list[str]) -> list[str]:
    """``args`` with each multi-value option of ``command`` given as separate words: one
    comma-separated word (``--cell 0,3``, ``--object=0.2,-0.2,0.8``) is split into its values.

    Raises a usage error naming the option, how many values it needs and the word it would read
    in their place when fewer values follow it (``--object 0.2 -0.2 --object-size 0.05 0.1``).
    """
    multi = {opt: p for p in command.params
             if getattr(p, "param_type_name", "") == "option" and (p.nargs or 1) > 1 for opt in p.opts}
    if not multi:
        return args
    if "--help" in args[: args.index("--") if "--" in args else len(args)]:
        return ["--help"]  # help answers whatever else is unfinished on the line
    names = {o for p in command.params for o in (*getattr(p, "opts", ()), *getattr(p, "secondary_opts", ()))}
    names |= {"--help"}
    out: list[str] = []
    i = 0
    while i < len(args):
        token = args[i]
        if token == "--":
            return out + list(args[i:])
        name, eq, inline = token.partition("=")
        param = multi.get(name if token.startswith("--") else token)
        if param is None:
            out.append(token)
            i += 1
            continue
        n = param.nargs
        following = ([inline] if eq else []) + list(args[i + 1:])
        used = 1 if eq else 0  # words of args[i + 1:] taken below, beyond an inline value
        if following and "," in following[0] and not _is_option_word(following[0], names):
            values = [v.strip() for v in following[0].split(",")]
            if len(values) != n:
                raise UsageError(f"{name} needs {n} values ({_values_word(param)}); "
                                 f"{following[0]!r} has {len(values)}")
            out += [name, *values]
            i += 1 + (0 if eq else 1)
            continue
        values = following[:n]
        short = next((k for k, v in enumerate(values) if _is_option_word(v, names)), None)
        if short is not None or len(values) < n:
            got = values[:short] if short is not None else values
            message = (f"{name} needs {n} values ({_values_word(param)}) but got {len(got)}"
                       + (f" ({' '.join(got)})" if got else ""))
            if short is not None:
                ordinal = _ORDINALS[short] if short < len(_ORDINALS) else f"value #{short + 1}"
                message += f": '{values[short]}' was read as the {ordinal}"
            raise UsageError(message)
        out += [name, *values]
        i += 1 + n - used
    return out


def _harden_parse(command: Any) -> None:
    """Split ``command``'s comma-separated multi-value words before Click parses them."""
    original = command.parse_args

    def parse_args(self: Any, ctx: Any, args: list[str]) -> list[str]:
        try:
            args = split_multi_values(self, list(args))
        except UsageError as exc:
            exc.ctx = ctx
            raise
        return original(ctx, args)

    command.parse_args = types.MethodType(parse_args, command)


def _plain_layout(command: Any) -> None:
    """Click's plain help layout for ``command``, and flags shown without a value (Typer's Rich
    table cuts option names and metavars at 80 columns and shows ``--json <bool>``)."""
    if hasattr(command, "rich_markup_mode"):
        command.rich_markup_mode = None
    for param in command.params:
        if getattr(param, "is_flag", False) and hasattr(param, "display_type_rich"):
            param.display_type_rich = types.MethodType(lambda self, ctx: None, param)
        if getattr(param, "param_type_name", "") == "option" and (param.nargs or 1) > 1:
            param.metavar = param.metavar or " ".join(["VALUE"] * param.nargs)
            if isinstance(param.default, (tuple, list)) and param.show_default is not False:
                # shown as it is typed (``1 0``), not as Click joins a tuple (``1, 0``)
                param.help = f"{param.help or ''}  [default: {' '.join(str(v) for v in param.default)}]".strip()
                param.show_default = False
    short_help = command.get_short_help_str

    def get_short_help_str(self: Any, limit: int = 45) -> str:
        return short_help(limit=1000)  # the commands list wraps a long first sentence, never cuts it

    command.get_short_help_str = types.MethodType(get_short_help_str, command)


def harden(command: Any) -> Any:
    """Add the checks above to every parameter of ``command`` and its subcommands, in place."""
    if getattr(command, "_base_placement_hardened", False):
        return command
    for param in command.params:
        _harden_param(param)
    _harden_help(command)
    _harden_parse(command)
    _plain_layout(command)
    command._base_placement_hardened = True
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
