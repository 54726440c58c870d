"""The ``base-placement`` command line (Typer). User errors exit with code 2, never a traceback.

Register a command in :data:`COMMANDS` or :data:`GROUPS` and it joins :data:`app` (built on first
use), inherits the checks of :mod:`base_placement.cli.usage` and the error handling of
:func:`main`. To answer quickly, :func:`main` builds only the command it is asked for (importing
only that command's module); ``base-placement --help`` and :func:`command` build the whole tree.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import os
import sys
import warnings
from typing import Any

import typer
from typer._click import exceptions as click_errors  # Typer >= 0.25 vendors its own Click

from base_placement.cli.output import (
    EXIT_FAILED,
    EXIT_INTERNAL,
    EXIT_OK,
    EXIT_USAGE,
    err,
    fail,
    one_line,
)
from base_placement.cli.usage import fill_optional_values, harden, usage_message
from base_placement.core.errors import BasePlacementError

#: The top-level commands: name -> (module of base_placement.cli, the command function in it).
COMMANDS = {"plan": ("plan", "plan_command"), "bench": ("bench", "bench_command"),
            "detect": ("detect", "detect_command"), "reach": ("reach", "reach_command"),
            "demo": ("sim", "demo_command")}
#: The command groups: name -> (module, the Typer sub-app in it).
GROUPS = {"sim": ("sim", "sim_app"), "gesture": ("gesture", "gesture_app"), "ros1": ("ros", "ros1_app"),
          "ros2": ("ros", "ros2_app"), "eval": ("evaluate", "eval_app")}


def _entry(module: str, attribute: str) -> Any:
    return getattr(importlib.import_module(f"base_placement.cli.{module}"), attribute)


def build_app() -> typer.Typer:
    """The Typer app with every command and group registered (imports every command module)."""
    app = typer.Typer(
        name="base-placement",
        help="Plan where a mobile manipulator should park its base to pick up an object.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
    )
    for name, (module, attribute) in COMMANDS.items():
        app.command(name)(_entry(module, attribute))
    for name, (module, attribute) in GROUPS.items():
        app.add_typer(_entry(module, attribute), name=name)
    app._base_placement_built = True  # type: ignore[attr-defined]
    return app


def __getattr__(name: str) -> Any:
    """``base_placement.cli.main.app``: the whole Typer app, built on first use."""
    if name == "app":
        globals()["app"] = build_app()
        return globals()["app"]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"warning: {one_line(message)}\n"


@functools.lru_cache(maxsize=1)
def command():  # noqa: ANN201 - a Typer-built Click command
    """The Click command tree of :data:`app`, with every parameter's type hardened (cli.usage)."""
    return harden(typer.main.get_command(globals().get("app") or __getattr__("app")))


def one_command(name: str):  # noqa: ANN201 - a Typer-built Click command
    """The hardened Click command (or group) of the top-level command ``name`` alone, built from
    its own module as :func:`command`'s tree has it; None for another name, or when :data:`app` is
    not the one :func:`build_app` makes (a test's: then only the whole tree knows its commands)."""
    if "app" in globals() and not getattr(globals()["app"], "_base_placement_built", False):
        return None
    return _built_alone(name) if name in COMMANDS or name in GROUPS else None


@functools.lru_cache(maxsize=None)
def _built_alone(name: str):  # noqa: ANN202
    if name in COMMANDS:
        single = typer.Typer(add_completion=False, pretty_exceptions_enable=False)
        single.command(name)(_entry(*COMMANDS[name]))
        return harden(typer.main.get_command(single))
    return harden(typer.main.get_group(_entry(*GROUPS[name])))


def command_for(args: list[str]) -> tuple[Any, str, list[str]]:
    """The Click command to run ``args`` with, its program name and its arguments: the top-level
    command ``args[0]`` alone (``base-placement NAME``) when it names one, else the whole tree."""
    if args and not args[0].startswith("-"):
        one = one_command(args[0])
        if one is not None:
            return one, f"base-placement {args[0]}", args[1:]
    return command(), "base-placement", args


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point: run a command and return its exit code.

    Every way a command can fail ends here, for all commands: a Click usage error (bad flag
    value, missing or unknown option) or a :class:`BasePlacementError` (bad file, impossible
    parameters) prints one line on stderr and returns 2; anything else unexpected prints one
    line naming the bug and returns 70 (set ``BASE_PLACEMENT_DEBUG=1`` for the traceback).
    """
    warnings.formatwarning = _one_line_warning
    try:
        args = fill_optional_values(sys.argv[1:] if argv is None else list(argv))
        cli, prog, args = command_for(args)
        code = cli.main(args=args, prog_name=prog, standalone_mode=False)
    except click_errors.NoArgsIsHelpError as exc:  # `base-placement sim`: the help, exit 2
        if exc.format_message().strip():  # Typer's Rich help has printed itself already
            sys.stderr.write(exc.format_message().rstrip() + "\n")
        return EXIT_USAGE
    except click_errors.UsageError as exc:
        fail(usage_message(exc))
        return EXIT_USAGE
    except click_errors.ClickException as exc:
        fail(exc.format_message())
        return exc.exit_code or EXIT_USAGE
    except typer.Abort:
        fail("aborted")
        return EXIT_FAILED
    except BasePlacementError as exc:
        fail(str(exc))
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. output piped into `head`
        _silence_stdout()
        return EXIT_FAILED
    except OSError as exc:  # a path the user gave cannot be read or written
        fail(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc))
        return EXIT_USAGE
    except UnicodeDecodeError as exc:  # a text reader given a binary file, wherever it reads
        fail(f"an input is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start}); "
             "is one of the files given binary or in another encoding?")
        return EXIT_USAGE
    except MemoryError:
        fail("out of memory: an input is too large for this machine")
        return EXIT_USAGE
    except KeyboardInterrupt:
        fail("interrupted")
        return 130
    except Exception as exc:  # a bug, not a user mistake: one line, a distinct exit code
        if os.environ.get("BASE_PLACEMENT_DEBUG"):
            raise
        fail(f"internal error ({type(exc).__name__}: {exc}); this is a bug, please report it "
             "(BASE_PLACEMENT_DEBUG=1 shows the traceback)")
        return EXIT_INTERNAL
    return code if isinstance(code, int) else EXIT_OK


def _silence_stdout() -> None:
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


if __name__ == "__main__":
    sys.exit(main())
