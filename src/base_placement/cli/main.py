"""The ``base-placement`` command line (Typer). User errors exit with code 2, never a traceback."""

from __future__ import annotations

import sys
import warnings

import typer

from base_placement.cli import bench, plan, sim
from base_placement.cli.output import EXIT_USAGE, fail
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
app.command("demo")(sim.demo_command)
app.add_typer(sim.sim_app, name="sim")


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point."""
    warnings.formatwarning = _one_line_warning
    try:
        app(args=argv, standalone_mode=True)
    except BasePlacementError as exc:
        fail(str(exc))
        return EXIT_USAGE
    except OSError as exc:  # a path the user gave cannot be read or written
        fail(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc))
        return EXIT_USAGE
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    except KeyboardInterrupt:
        fail("interrupted")
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
