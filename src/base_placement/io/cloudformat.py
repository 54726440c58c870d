"""PLY and PCD headers, parsed and checked against the data that follows them.

A loader that trusts a reader's partial result plans on a corrupt file; this module reads the
header itself and reads the x, y, z columns of fixed-size records with NumPy, so that a file whose
data does not match its header (a vertex count with too little data, a binary body cut short, an
ASCII body that is not numbers, no ``z`` property) is a :class:`FileFormatError` naming the file.
Layouts NumPy cannot read directly (PLY list properties before or in the vertices, compressed PCD)
return ``None`` from :func:`read_fixed_records`; the caller then reads them another way and
compares the count with :attr:`CloudHeader.points`.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from base_placement.core.errors import FileFormatError

MAX_HEADER_BYTES = 1 << 16

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4",
              ("I", 8): "i8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4", ("U", 8): "u8"}


@dataclass(frozen=True)
class CloudHeader:
    """What a header promises: ``points`` records of ``dtype`` starting at byte ``data_offset``.

    ``encoding`` is ``"ascii"``, ``"binary"`` (with ``dtype``'s byte order) or ``"other"``
    (a layout read by Open3D: PLY list properties, compressed PCD). ``skip_records`` ASCII lines
    (or ``skip_bytes`` binary bytes) of other PLY elements come before the points.
    """

    points: int
    dtype: np.dtype | None
    encoding: str
    data_offset: int
    skip_records: int = 0
    skip_bytes: int = 0
    min_data_bytes: int = 0
    min_lines: int = 0


def parse_header(path: Path, data: bytes) -> CloudHeader:
    """Parse the header of a ``.ply`` or ``.pcd`` file whose bytes are ``data``."""
    if path.suffix.lower() == ".ply":
        return _parse_ply(path, data)
    return _parse_pcd(path, data)


def check_size(path: Path, data: bytes, header: CloudHeader) -> None:
    """Refuse a file shorter than its header's smallest possible data (any layout)."""
    have = len(data) - header.data_offset
    if have < header.min_data_bytes:
        raise FileFormatError(
            f"cloud file {path} is truncated: its header needs at least {header.min_data_bytes:,} "
            f"bytes of data, {max(have, 0):,} follow")
    if header.min_lines:
        lines = len(data[header.data_offset:].split())
        if lines < header.min_lines:
            raise FileFormatError(
                f"cloud file {path} is truncated: its header declares {header.min_lines:,} "
                f"records, it holds at most {lines:,}")


def read_fixed_records(path: Path, data: bytes, header: CloudHeader) -> np.ndarray | None:
    """The (N, 3) float64 x, y, z of the records, or None if the layout needs another reader."""
    check_size(path, data, header)
    if header.encoding == "other" or header.dtype is None:
        return None
    n = header.points
    if header.encoding == "binary":
        start = header.data_offset + header.skip_bytes
        need = n * header.dtype.itemsize
        have = len(data) - start
        if have < need:
            raise FileFormatError(
                f"cloud file {path} is truncated: its header declares {n:,} points "
                f"({need:,} bytes of data) but only {max(have, 0):,} bytes follow")
        rec = np.frombuffer(data, dtype=header.dtype, count=n, offset=start)
    else:
        text = data[header.data_offset:].decode("ascii", errors="replace")
        lines = io.StringIO(text)
        for _ in range(header.skip_records):  # lines of PLY elements before the vertices
            if not lines.readline():
                break
        try:
            with warnings.catch_warnings():  # "input contained no data": reported below
                warnings.simplefilter("ignore")
                rows = np.loadtxt(lines, dtype=np.float64, max_rows=n, ndmin=2) if n else \
                    np.zeros((0, len(header.dtype.names)))
        except ValueError as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else "not numbers"
            raise FileFormatError(f"cloud file {path}: its ASCII data cannot be read: {reason}") from None
        if len(rows) < n:
            raise FileFormatError(
                f"cloud file {path} is truncated: its header declares {n:,} points but holds {len(rows):,}")
        if rows.shape[1] != len(header.dtype.names):
            raise FileFormatError(
                f"cloud file {path}: rows hold {rows.shape[1]} values, the header declares "
                f"{len(header.dtype.names)} properties")
        names = list(header.dtype.names)
        return rows[:, [names.index("x"), names.index("y"), names.index("z")]]
    return np.stack([rec[c].astype(np.float64) for c in ("x", "y", "z")], axis=1)


def _header_lines(path: Path, data: bytes, end_marker: bytes | None) -> tuple[list[str], int]:
    """Header lines (decoded) and the offset of the first data byte."""
    head = data[:MAX_HEADER_BYTES]
    lines, offset = [], 0
    while True:
        nl = head.find(b"\n", offset)
        if nl < 0:
            raise FileFormatError(f"cloud file {path} has no complete header "
                                  f"(no end of header in the first {MAX_HEADER_BYTES:,} bytes)")
        raw = head[offset:nl].rstrip(b"\r")
        offset = nl + 1
        try:
            line = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise FileFormatError(f"cloud file {path}: its header is not ASCII text") from None
        lines.append(line)
        if end_marker is not None and raw.strip() == end_marker:
            return lines, offset
        if end_marker is None and line.upper().startswith("DATA"):
            return lines, offset


def _count(path: Path, text: str, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise FileFormatError(f"cloud file {path}: {what} must be an integer, got {text!r}") from None
    if value < 0:
        raise FileFormatError(f"cloud file {path}: {what} must be >= 0, got {value}")
    return value


def _parse_ply(path: Path, data: bytes) -> CloudHeader:
    if not data.startswith(b"ply"):
        raise FileFormatError(f"cloud file {path} could not be parsed as PLY: it does not start with 'ply'")
    lines, offset = _header_lines(path, data, b"end_header")
    fmt = None
    elements: list[tuple[str, int, list[tuple]]] = []  # (name, count, [(prop, type[, list count type])])
    for line in lines[1:-1]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            elements.append((words[1], _count(path, words[2], f"element {words[1]} count"), []))
        elif words[0] == "property" and elements:
            if len(words) == 5 and words[1] == "list" and words[2] in _PLY_TYPES and words[3] in _PLY_TYPES:
                elements[-1][2].append((words[4], None, _PLY_TYPES[words[2]]))
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1][2].append((words[2], _PLY_TYPES[words[1]]))
            else:
                raise FileFormatError(f"cloud file {path}: bad PLY property line {line!r}")
        else:
            raise FileFormatError(f"cloud file {path}: bad PLY header line {line!r}")
    orders = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
    if fmt not in orders:
        raise FileFormatError(f"cloud file {path}: PLY format must be ascii, binary_little_endian "
                              f"or binary_big_endian, got {fmt!r}")
    index = next((i for i, e in enumerate(elements) if e[0] == "vertex"), None)
    if index is None:
        raise FileFormatError(f"cloud file {path}: PLY header declares no 'element vertex'")
    _, count, props = elements[index]
    names = [p[0] for p in props]
    missing = [c for c in ("x", "y", "z") if c not in names]
    if missing:
        raise FileFormatError(f"cloud file {path}: PLY vertices have no {', '.join(missing)} "
                              f"property (they have {', '.join(names) or 'none'})")
    if len(set(names)) != len(names):
        raise FileFormatError(f"cloud file {path}: PLY vertex properties repeat a name")
    order = orders[fmt]
    if fmt == "ascii":
        floor = {"min_lines": sum(e[1] for e in elements)}
    else:  # each list holds at least its length field
        floor = {"min_data_bytes": sum(e[1] * sum(np.dtype(p[1] or p[2]).itemsize for p in e[2])
                                       for e in elements)}
    if any(p[1] is None for p in props):  # list properties: variable-size records
        return CloudHeader(count, None, "other", offset, **floor)
    dtype = np.dtype([(n, order + t) for n, t in props])
    if fmt == "ascii":
        return CloudHeader(count, dtype, "ascii", offset, skip_records=sum(e[1] for e in elements[:index]),
                           **floor)
    before = elements[:index]
    if any(p[1] is None for e in before for p in e[2]):
        return CloudHeader(count, None, "other", offset, **floor)
    skip = sum(e[1] * np.dtype([(n, order + t) for n, t in e[2]]).itemsize for e in before if e[2])
    return CloudHeader(count, dtype, "binary", offset, skip_bytes=skip, **floor)


def _parse_pcd(path: Path, data: bytes) -> CloudHeader:
    lines, offset = _header_lines(path, data, None)
    fields: dict[str, list[str]] = {}
    for line in lines:
        words = line.split()
        if words and not words[0].startswith("#"):
            fields[words[0].upper()] = words[1:]
    for key in ("FIELDS", "SIZE", "TYPE", "DATA"):
        if key not in fields:
            raise FileFormatError(f"cloud file {path}: PCD header has no {key} line")
    names = fields["FIELDS"]
    sizes, types = fields["SIZE"], fields["TYPE"]
    counts = fields.get("COUNT", ["1"] * len(names))
    if not (len(names) == len(sizes) == len(types) == len(counts)):
        raise FileFormatError(f"cloud file {path}: PCD FIELDS, SIZE, TYPE and COUNT differ in length")
    missing = [c for c in ("x", "y", "z") if c not in names]
    if missing:
        raise FileFormatError(f"cloud file {path}: PCD has no {', '.join(missing)} field "
                              f"(it has {', '.join(names)})")
    if "POINTS" in fields and fields["POINTS"]:
        points = _count(path, fields["POINTS"][0], "POINTS")
    else:
        width = _count(path, (fields.get("WIDTH") or ["?"])[0], "WIDTH")
        height = _count(path, (fields.get("HEIGHT") or ["1"])[0], "HEIGHT")
        points = width * height
    encoding = (fields["DATA"] or ["?"])[0].lower()
    if encoding not in ("ascii", "binary", "binary_compressed"):
        raise FileFormatError(f"cloud file {path}: PCD DATA must be ascii, binary or "
                              f"binary_compressed, got {encoding!r}")
    parts = []
    for name, size, kind, n in zip(names, sizes, types, counts):
        key = (kind.upper(), _count(path, size, "SIZE"))
        if key not in _PCD_TYPES:
            raise FileFormatError(f"cloud file {path}: PCD field {name} has unknown TYPE/SIZE {kind}/{size}")
        repeat = _count(path, n, "COUNT")
        if name in ("x", "y", "z") and repeat != 1:
            raise FileFormatError(f"cloud file {path}: PCD field {name} must have COUNT 1")
        if repeat == 0:
            continue
        parts.append((name if name != "_" else f"_pad{len(parts)}", "<" + _PCD_TYPES[key],
                      () if repeat == 1 else (repeat,)))
    if len({p[0] for p in parts}) != len(parts):
        raise FileFormatError(f"cloud file {path}: PCD FIELDS repeat a name")
    if encoding == "binary_compressed":
        return CloudHeader(points, None, "other", offset)
    dtype = np.dtype(parts)
    if encoding == "ascii":
        if any(p[2] for p in parts):  # multi-valued fields: columns do not map 1:1 to names
            return CloudHeader(points, None, "other", offset)
        return CloudHeader(points, dtype, "ascii", offset)
    return CloudHeader(points, dtype, "binary", offset)
