"""Checks of the files and paths a user names: existence, kind, encoding, YAML, output paths.

Every function takes ``what``, the words naming the file to the user (``"map file"``,
``"--figure"``), and raises :class:`~base_placement.core.errors.FileFormatError` with a message
holding ``what`` and the path. Nothing here creates or writes anything: output paths are only
checked, so a command can validate all its inputs before it touches the disk.

YAML is read as YAML 1.2 reads numbers (``5e-1`` and ``1e3`` are floats, where PyYAML's YAML 1.1
reads them as text); mappings must have text keys.
"""

from __future__ import annotations

import os
import re
from functools import lru_cache
from pathlib import Path

from base_placement.core.errors import FileFormatError

#: Text inputs (map YAML, configs) are a few lines; anything larger is not one of them.
MAX_TEXT_BYTES = 1 << 20


def input_file(path: str | Path, what: str) -> Path:
    """``path`` as a Path that names an existing regular file (not a directory)."""
    path = Path(path)
    try:
        if path.is_dir():
            raise FileFormatError(f"{what} {path} is a directory, not a file")
        if not path.is_file():
            raise FileFormatError(f"{what} not found: {path}")
    except FileFormatError:
        raise
    except (OSError, ValueError) as exc:  # e.g. a name too long, or holding a NUL byte
        raise FileFormatError(f"{what} {path!s} cannot be used: {_reason(exc)}") from None
    return path


def read_text(path: str | Path, what: str, *, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of an existing file (a BOM is allowed), with a clear error otherwise."""
    path = input_file(path, what)
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise FileFormatError(
                f"{what} {path} is {size:,} bytes; a text file of this kind is at most "
                f"{max_bytes:,} bytes (is it the right file?)"
            )
        data = path.read_bytes()
    except FileFormatError:
        raise
    except OSError as exc:
        raise FileFormatError(f"{what} {path} cannot be read: {_reason(exc)}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        hint = " (it looks like an image or binary file)" if _looks_binary(data) else ""
        raise FileFormatError(
            f"{what} {path} is not UTF-8 text: byte 0x{data[exc.start]:02x} at offset {exc.start}{hint}"
        ) from None


def load_yaml_mapping(path: str | Path, what: str, *, empty_ok: bool = False) -> dict:
    """Parse a file holding a YAML mapping with text keys (``{}`` for an empty file if allowed)."""
    import yaml  # here: commands that read no YAML skip it

    text = read_text(path, what)
    try:
        value = yaml.load(text, Loader=_loader())  # noqa: S506 - a SafeLoader
    except yaml.YAMLError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FileFormatError(f"{what} {path} is not valid YAML: {first}") from None
    except RecursionError:
        raise FileFormatError(f"{what} {path} is nested too deeply to be a {what}") from None
    if value is None and empty_ok:
        return {}
    if not isinstance(value, dict):
        raise FileFormatError(f"{what} {path} must hold a YAML mapping of keys to values, "
                              f"got {type(value).__name__ if value is not None else 'nothing'}")
    bad = [k for k in value if not isinstance(k, str)]
    if bad:
        raise FileFormatError(f"{what} {path}: keys must be text, got {bad[0]!r}")
    return value


#: Image formats the figures are written in (Matplotlib's savefig, chosen by suffix).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def output_file(path: str | Path, what: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """Check that a file could be written at ``path`` (without creating anything).

    With ``suffixes``, the file name must end in one of them (case-insensitive).
    """
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes and not path.is_dir():
        raise FileFormatError(f"{what} {path} must end in {', '.join(suffixes)}")
    try:
        if path.is_dir():
            raise FileFormatError(f"{what} {path} is a directory; give a file name")
        if path.exists() and not os.access(path, os.W_OK):
            raise FileFormatError(f"{what} {path} exists and is not writable")
        _creatable(path.parent, what, path)
    except FileFormatError:
        raise
    except (OSError, ValueError) as exc:
        raise FileFormatError(f"{what} {path!s} cannot be used: {_reason(exc)}") from None
    return path


def output_dir(path: str | Path, what: str) -> Path:
    """Check that ``path`` is, or could be created as, a writable directory (creating nothing)."""
    path = Path(path)
    try:
        if path.exists() and not path.is_dir():
            raise FileFormatError(f"{what} {path} exists and is not a directory")
        _creatable(path, what, path)
    except FileFormatError:
        raise
    except (OSError, ValueError) as exc:
        raise FileFormatError(f"{what} {path!s} cannot be used: {_reason(exc)}") from None
    return path


def _creatable(directory: Path, what: str, shown: Path) -> None:
    """The nearest existing ancestor of ``directory`` must be a writable directory."""
    probe = directory if str(directory) else Path(".")
    while not probe.exists():
        if probe.is_symlink():
            raise FileFormatError(f"{what} {shown}: {probe} is a broken symbolic link")
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise FileFormatError(f"{what} {shown}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise FileFormatError(f"{what} {shown}: directory {probe} is not writable")


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc) or type(exc).__name__


def _looks_binary(data: bytes) -> bool:
    head = data[:512]
    return b"\x00" in head or head.startswith((b"P5", b"P2", b"\x89PNG", b"BM", b"GIF8"))


@lru_cache(maxsize=1)
def _loader() -> type:
    """A SafeLoader that also reads YAML 1.2 floats without a dot (``5e-1``, ``1E3``); made on
    first use, so that commands reading no YAML do not import PyYAML."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"),
    )
    return Loader
