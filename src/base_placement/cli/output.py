"""Shared CLI plumbing: consoles, JSON output and turning user errors into exit code 2.

The consoles print plain text: Rich markup is *not* interpreted (``markup=False``), so a path or
value the user typed (``/data/[x]/map.yaml``) is printed as given, never eaten or mistaken for a
style. Style literal text with :func:`styled` (or pass ``rich.text.Text``).
"""

from __future__ import annotations

import json
import sys
from typing import Any

from rich.console import Console
from rich.text import Text

#: Human-readable output goes to stdout; warnings, progress and errors to stderr, so that
#: ``--json`` leaves exactly one JSON object on stdout.
out = Console(highlight=False, markup=False)
err = Console(stderr=True, highlight=False, markup=False)

#: 0 done, 1 the task failed (e.g. a pick), 2 a user mistake, 70 a bug (EX_SOFTWARE).
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 70


def _default(value: Any) -> Any:
    np = sys.modules.get("numpy")  # a NumPy value means NumPy is loaded: no import needed here
    if np is not None and isinstance(value, (np.generic, np.ndarray)):
        return value.tolist() if isinstance(value, np.ndarray) else value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def print_json(payload: dict) -> None:
    """Write ``payload`` as one JSON object on stdout."""
    sys.stdout.write(json.dumps(payload, default=_default, indent=2) + "\n")
    sys.stdout.flush()


def styled(*parts: str | tuple[str, str]) -> Text:
    """Plain text from parts, each a string or ``(string, style)``: ``styled(("ok", "green"), " 3/5")``."""
    text = Text()
    for part in parts:
        text.append(*((part,) if isinstance(part, str) else part))
    return text


def one_line(message: object) -> str:
    """``message`` as a single line (line breaks become "; ")."""
    lines = [line.strip() for line in str(message).splitlines() if line.strip()]
    return "; ".join(lines) or "unknown error"


def warn(message: str) -> None:
    """Print a one-line warning on stderr (plain text, no markup)."""
    err.print(styled(("warning:", "yellow"), " " + one_line(message)), soft_wrap=True)


def fail(message: str) -> None:
    """Print a one-line error on stderr (the caller exits with :data:`EXIT_USAGE`)."""
    err.print(styled(("error:", "bold red"), " " + one_line(message)), soft_wrap=True)
