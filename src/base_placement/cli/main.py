"""The ``base-placement`` command line (Typer). User errors exit with code 2, never a traceback.

Register a command on :data:`app` and it inherits the checks of :mod:`base_placement.cli.usage`
and the error handling of :func:`main`.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import warnings

import typer
from typer._click import exceptions as click_errors  # Typer >= 0.25 vendors its own Click

from base_placement.cli import bench, detect, evaluate, gesture, plan, reach, ros, sim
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

app = typer.Typer(
    name="base-placement",
    help="Plan where a mobile manipulator should park its base to pick up an object.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.command("plan")(plan.plan_command)
app.command("bench")(bench.bench_command)
app.command("detect")(detect.detect_command)
app.command("reach")(reach.reach_command)
app.command("demo")(sim.demo_command)
app.add_typer(sim.sim_app, name="sim")
app.add_typer(gesture.gesture_app, name="gesture")
app.add_typer(ros.ros1_app, name="ros1")
app.add_typer(ros.ros2_app, name="ros2")
app.add_typer(evaluate.eval_app, name="eval")


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"warning: {one_line(message)}\n"


@functools.lru_cache(maxsize=1)
def command():  # noqa: ANN201 - a Typer-built Click command
    """The Click command tree of :data:`app`, with every parameter's type hardened (cli.usage)."""
    return harden(typer.main.get_command(app))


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
        code = command().main(args=args, prog_name="base-placement", standalone_mode=False)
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
