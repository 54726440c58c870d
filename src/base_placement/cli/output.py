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



def _cell_text(cell: Any) -> str:
    return cell.plain if isinstance(cell, Text) else str(cell)


def plain_table(table: Any) -> str:
    """A Rich ``table`` as plain text: its title, then the header and the rows in columns two
    spaces apart, each as wide as its widest value (nothing cut, whatever the width)."""
    columns = table.columns
    header = [_cell_text(c.header) for c in columns]
    rows = [[_cell_text(cell) for cell in cells] for cells in zip(*(c._cells for c in columns))]
    widths = [max(len(v) for v in col) for col in zip(header, *rows)] if columns else []

    def line(values: list[str]) -> str:
        return "  ".join(v.rjust(w) if c.justify == "right" else v.ljust(w)
                         for v, w, c in zip(values, widths, columns)).rstrip()

    title = [_cell_text(table.title)] if table.title else []
    return "\n".join([*title, line(header), *(line(r) for r in rows)])


class TableConsole(Console):
    """A Console whose tables show every value whole: on a terminal wide enough for the whole
    table, Rich's table; in a narrower terminal, a pipe or a file, the plain layout of
    :func:`plain_table` (Rich would cut values with "…" to fit)."""

    def print(self, *objects: Any, **kwargs: Any) -> None:  # noqa: A003 - Console's own name
        from rich.table import Table

        tables = [o for o in objects if isinstance(o, Table)]
        if not tables:
            return super().print(*objects, **kwargs)
        for obj in objects:
            if isinstance(obj, Table) and not (self.is_terminal and self._fits(obj)):
                super().print(plain_table(obj), **{**kwargs, "soft_wrap": True})
            else:
                super().print(obj, **kwargs)
        return None

    def _fits(self, table: Any) -> bool:
        """Whether Rich can draw ``table`` at this console's width with every value on one line."""
        from rich.measure import Measurement

        wide = self.options.update(width=10_000, max_width=10_000)
        return Measurement.get(self, wide, table).maximum <= self.width


#: Human-readable output goes to stdout; warnings, progress and errors to stderr, so that
#: ``--json`` leaves exactly one JSON object on stdout.
out = TableConsole(highlight=False, markup=False)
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
