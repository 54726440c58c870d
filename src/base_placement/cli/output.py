"""Shared CLI plumbing: consoles, JSON output and turning user errors into exit code 2."""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np
from rich.console import Console

#: Human-readable output goes to stdout; warnings, progress and errors to stderr, so that
#: ``--json`` leaves exactly one JSON object on stdout.
out = Console(highlight=False)
err = Console(stderr=True, highlight=False)

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def _default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def print_json(payload: dict) -> None:
    """Write ``payload`` as one JSON object on stdout."""
    sys.stdout.write(json.dumps(payload, default=_default, indent=2) + "\n")
    sys.stdout.flush()


def warn(message: str) -> None:
    err.print(f"[yellow]warning:[/yellow] {message}")


def fail(message: str) -> None:
    """Print a one-line error on stderr (the caller exits with :data:`EXIT_USAGE`)."""
    err.print(f"[bold red]error:[/bold red] {message}", soft_wrap=True)
