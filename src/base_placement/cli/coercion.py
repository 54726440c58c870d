"""Typer's value coercion without pydantic for plain path and string parameters.

Typer (0.29) turns every parameter's command-line text into its Python value through a pydantic
``TypeAdapter``, built on first use; importing pydantic for it costs every command that is given
a value about 70 ms of start-up (of ``base-placement detect``'s 0.5 s). Most parameters here are
a ``Path`` or a ``str`` with no parser of their own, and for them the coercion is trivial: the text
as given, or ``Path(text)`` followed by Typer's own path checks (``exists``, ``file_okay``,
``dir_okay``, ``readable``, ``writable``; the same messages). :func:`plain_coercion` gives such a
parameter that coercion. Every other parameter, and any value that is not text, still goes
through Typer's pydantic adapter, built as Typer builds it.

This reaches into Typer's private coercion layer (``typer._coercion``); if a Typer release moves
it, :func:`plain_coercion` does nothing and Typer coerces everything as before.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import Any

try:
    from typer._coercion import RuntimeParam, build_runtime_param
    from typer._param_types import coerce_cli_path
except ImportError:  # another Typer: leave its coercion alone
    RuntimeParam = None  # type: ignore[assignment,misc]


if RuntimeParam is not None:

    @dataclass(frozen=True)
    class _PlainRuntimeParam(RuntimeParam):  # type: ignore[misc,valid-type]
        """Text to ``str`` or ``Path`` without pydantic; anything else through Typer's adapter."""

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            if self.annotation is str and isinstance(value, str):
                return value
            if self.annotation is Path and isinstance(value, (str, PurePath)):
                return coerce_cli_path(Path(value), self.parameter_info, path_type=Path, param=param, ctx=ctx)
            return build_runtime_param(param.type_descriptor)._coerce_value(value, param=param, ctx=ctx)


def _plain(descriptor: Any) -> bool:
    """Whether a Typer parameter's type descriptor is a lone ``Path`` or ``str`` that Typer would
    coerce with no parser or path option of its own beyond the checks of ``coerce_cli_path``."""
    info = descriptor.parameter_info
    if descriptor.annotation not in (Path, str) or descriptor.file_annotation is not None:
        return False
    if getattr(info, "parser", None) is not None or getattr(info, "click_type", None) is not None:
        return False
    return not (getattr(info, "allow_dash", False) or getattr(info, "path_type", None) is not None
                or getattr(info, "resolve_path", False))


def plain_coercion(param: Any) -> None:
    """Give a Typer ``param`` whose value is a plain ``Path`` or ``str`` the pydantic-free
    coercion above (in place; any other parameter is left as it is)."""
    if RuntimeParam is None or getattr(param, "_runtime_param", "absent") is not None:
        return  # not a Typer parameter, or its coercion already built
    descriptor = getattr(param, "type_descriptor", None)
    if descriptor is None or not _plain(descriptor):
        return
    param._runtime_param = _PlainRuntimeParam(parameter_info=descriptor.parameter_info,
                                              annotation=descriptor.annotation)
