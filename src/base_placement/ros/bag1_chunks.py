"""Raw messages of chosen connections of a ROS 1 bag (format 2.0), read chunk by chunk in bulk.

A ROS 1 bag keeps its messages in chunks (compressed with bz2 or lz4, or not), each a run of
records: a header (``uint32`` length, then fields of ``uint32`` size and ``name=value``; for
message data ``op`` = 2, ``conn`` a ``uint32``, ``time`` two ``uint32``: seconds, nanoseconds)
followed by the data (``uint32`` length, then the serialised message). The bag's index, at its
end, lists for each connection every message's recording time, chunk and offset in the
decompressed chunk.

``rosbags``' ROS 1 reader parses that index when it opens a bag, then reads message by message
(a header parse and a few Python calls per message). :func:`read_raw_messages` reuses what it
parsed (``Reader.indexes``, and ``Reader.chunks`` with their decompressors, so the libraries
rosbags uses: none, ``bz2``, ``lz4.frame``), reads and decompresses only the chunks holding the
wanted connections, each once, and splits their message records at the indexed offsets with
array operations: records whose header has the layout of the first one (the same length, field
names and order; rosbags and ``rosbag`` write one layout) are read through gathered NumPy
views; any other (another field order, or a connection record before the message, which
rosbags also skips) is walked in Python. Each record's ``op``, ``conn`` and ``time`` must match
the index and its data must fit in its chunk; a short or undecompressable chunk or a record
that does not fit raises :class:`BagChunkError` naming the chunk and offset.

The messages come out in the order ``Reader.messages`` yields them (by recording time; equal
times in the order of the connections given, then in index order), so a consumer that depends
on order (a tf buffer: the latest sample of an edge wins) gets the same answer either way.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import chain
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from base_placement.core.errors import FileFormatError

OP_MSGDATA = 2
OP_CONNECTION = 7
_U32 = struct.Struct("<I")


class BagChunkError(FileFormatError):
    """A chunk of a ROS 1 bag, or a message record in it, does not match the bag's index."""


class _RecordError(Exception):
    """A message record is malformed: ``args`` are the problem and (once known) the record's
    row among those asked for (the caller adds where)."""


@dataclass(frozen=True)
class RawMessages:
    """Serialised messages in one buffer, in reading order: message ``i`` is
    ``data[offsets[i]:offsets[i] + lengths[i]]``, recorded at ``time_ns[i]`` (ns of ROS time) on
    connection ``connection[i]`` (an index into the connections asked for)."""

    data: np.ndarray        # (B,) uint8
    offsets: np.ndarray     # (N,) int64
    lengths: np.ndarray     # (N,) int64
    connection: np.ndarray  # (N,) int64
    time_ns: np.ndarray     # (N,) int64

    def __len__(self) -> int:
        return len(self.offsets)

    def raw(self, i: int) -> bytes:
        """The bytes of message ``i``."""
        return self.data[self.offsets[i]:self.offsets[i] + self.lengths[i]].tobytes()

    @classmethod
    def from_records(cls, records: Sequence[tuple[int, int, bytes]]) -> RawMessages:
        """From ``(connection index, time ns, raw bytes)`` triples, in order."""
        n = len(records)
        lengths = np.fromiter((len(r[2]) for r in records), dtype=np.int64, count=n)
        return cls(np.frombuffer(b"".join(r[2] for r in records), dtype=np.uint8),
                   np.cumsum(lengths) - lengths, lengths,
                   np.fromiter((r[0] for r in records), dtype=np.int64, count=n),
                   np.fromiter((r[1] for r in records), dtype=np.int64, count=n))


def indexed_reader(connections: Sequence[Any]) -> tuple[Any | None, str]:
    """The ``rosbags.rosbag1.Reader`` that owns every one of ``connections`` (rosbags
    ``Connection`` objects), if its parsed index is usable, else ``None`` and why ("" when the
    connections are not of a ROS 1 bag at all)."""
    try:
        from rosbags.rosbag1 import Reader
    except ImportError:  # pragma: no cover - rosbags is a dependency
        return None, ""
    owners = {id(c.owner): c.owner for c in connections}
    if not owners or not all(isinstance(o, Reader) for o in owners.values()):
        return None, ""
    if len(owners) > 1:
        return None, "the connections come from several bags"
    owner = next(iter(owners.values()))
    indexes, chunks = getattr(owner, "indexes", None), getattr(owner, "chunks", None)
    if not (isinstance(indexes, dict) and isinstance(chunks, dict) and getattr(owner, "bio", None)):
        return None, "this rosbags version's ROS 1 reader keeps no parsed index"
    entry = next((lst[0] for lst in indexes.values() if lst), None)
    chunk = next(iter(chunks.values()), None)
    if (entry is not None and len(entry) != 3) or (chunk is not None and not all(
            hasattr(chunk, a) for a in ("datasize", "datapos", "decompressor"))):
        return None, "this rosbags version's ROS 1 index has another shape"
    return owner, ""


def read_raw_messages(reader: Any, connections: Sequence[Any], where: str = "bag") -> RawMessages:
    """Every message of ``connections`` of the open ``rosbags.rosbag1.Reader`` ``reader`` (see
    :func:`indexed_reader`), in the order ``reader.messages(connections)`` would yield them.
    ``where`` prefixes errors ("bag PATH")."""
    index = [_index_array(reader.indexes.get(c.id, ())) for c in connections]
    entries = np.concatenate([np.zeros((0, 3), dtype=np.int64), *index])  # time, chunk, offset
    source = np.repeat(np.arange(len(connections)), [len(i) for i in index])
    ids = np.array([c.id for c in connections], dtype=np.int64)[source]
    starts = np.zeros(len(entries), dtype=np.int64)
    lengths = np.zeros(len(entries), dtype=np.int64)
    pieces, base, layout = [], 0, None
    by_chunk = np.argsort(entries[:, 1], kind="stable")
    positions, first = np.unique(entries[by_chunk, 1], return_index=True)
    for pos, rows in zip(positions.tolist(), np.split(by_chunk, first[1:])):
        raw = _chunk_data(reader, pos, f"{where}: chunk at byte {pos}")
        try:
            record_starts, record_lengths, layout = _split(
                raw, entries[rows, 2], ids[rows], entries[rows, 0], layout)
        except _RecordError as exc:
            message, row = exc.args
            raise BagChunkError(f"{where}: chunk at byte {pos}, record at offset "
                                f"{entries[rows[row], 2]} ({connections[source[rows[row]]].topic}): "
                                f"{message}") from None
        piece, piece_starts = _compact(np.frombuffer(raw, dtype=np.uint8), record_starts, record_lengths)
        starts[rows], lengths[rows] = base + piece_starts, record_lengths
        pieces.append(piece)
        base += len(piece)
    order = np.argsort(entries[:, 0], kind="stable")  # rosbags' merge: time, connection, index
    data = np.concatenate(pieces) if pieces else np.zeros(0, dtype=np.uint8)
    return RawMessages(data, starts[order], lengths[order], source[order], entries[order, 0])


def _index_array(entries: Sequence[tuple[int, int, int]]) -> np.ndarray:
    """rosbags' ``IndexData`` list as (N, 3) int64: time ns, chunk position, offset."""
    flat = np.fromiter(chain.from_iterable(entries), dtype=np.int64, count=3 * len(entries))
    return flat.reshape(-1, 3)


def _chunk_data(reader: Any, pos: int, what: str) -> bytes:
    """The decompressed data of the chunk at ``pos``, as rosbags would read it."""
    chunk = reader.chunks.get(pos)
    if chunk is None:
        raise BagChunkError(f"{what} is named by the index but was not found")
    try:
        reader.bio.seek(chunk.datapos)
        raw = reader.bio.read(chunk.datasize)
    except OSError as exc:
        raise BagChunkError(f"{what} cannot be read ({exc})") from None
    if len(raw) != chunk.datasize:
        raise BagChunkError(f"{what} is truncated: {len(raw)} of {chunk.datasize} bytes "
                            f"(the bag was cut short or changed while open)")
    try:
        return chunk.decompressor(raw)
    except (OSError, ValueError, RuntimeError, EOFError) as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BagChunkError(f"{what} cannot be decompressed ({detail})") from None


@dataclass(frozen=True)
class _Layout:
    """A message record header's layout: its length, the bytes that must match (field sizes,
    names, ``op``), and where the ``conn`` and ``time`` values are (from the header's start)."""

    size: int
    fixed: np.ndarray   # (size,) bool
    expect: np.ndarray  # (size,) uint8
    conn: int
    time: int


def _fields(chunk: bytes, pos: int) -> tuple[dict[str, tuple[int, int]], int]:
    """The header at ``pos``: field name -> (value start, value end), and where it ends."""
    if pos < 0 or pos + 4 > len(chunk):
        raise _RecordError(f"no record header at offset {pos} of a {len(chunk)}-byte chunk")
    (size,) = _U32.unpack_from(chunk, pos)
    at, end = pos + 4, pos + 4 + size
    if end > len(chunk):
        raise _RecordError(f"a record header of {size} bytes runs past the chunk's end")
    fields: dict[str, tuple[int, int]] = {}
    while at < end:
        if at + 4 > end:
            raise _RecordError("a record header field's size is cut off")
        (n,) = _U32.unpack_from(chunk, at)
        if at + 4 + n > end:
            raise _RecordError("a record header field runs past its header")
        eq = chunk.find(b"=", at + 4, at + 4 + n)
        if eq < 0:
            raise _RecordError("a record header field has no '='")
        fields[chunk[at + 4:eq].decode(errors="replace")] = (eq + 1, at + 4 + n)
        at += 4 + n
    return fields, end


def _walk(chunk: bytes, pos: int) -> tuple[int, dict[str, tuple[int, int]], int]:
    """The message record at ``pos`` (past connection records, as rosbags skips them): its
    position, header fields and header end."""
    while True:
        fields, end = _fields(chunk, pos)
        op = fields.get("op")
        if op is None or op[1] - op[0] != 1:
            raise _RecordError("a record header has no one-byte 'op' field")
        if chunk[op[0]] != OP_CONNECTION:
            break
        if end + 4 > len(chunk):
            raise _RecordError("a connection record's data length is cut off")
        pos = end + 4 + _U32.unpack_from(chunk, end)[0]
    if chunk[op[0]] != OP_MSGDATA:
        raise _RecordError(f"the indexed record is op {chunk[op[0]]}, not message data ({OP_MSGDATA})")
    for name, size in (("conn", 4), ("time", 8)):
        if name not in fields or fields[name][1] - fields[name][0] != size:
            raise _RecordError(f"the message record's header has no {size}-byte {name!r} field")
    return pos, fields, end


def _layout(chunk: bytes, pos: int, fields: dict[str, tuple[int, int]], end: int) -> _Layout:
    """The layout of the message record header at ``pos`` (walked by :func:`_walk`)."""
    head = pos + 4
    expect = np.frombuffer(chunk[head:end], dtype=np.uint8)
    fixed = np.ones(len(expect), dtype=bool)
    for name in ("conn", "time"):
        fixed[fields[name][0] - head:fields[name][1] - head] = False
    return _Layout(len(expect), fixed, expect, fields["conn"][0] - head, fields["time"][0] - head)


def _u32_at(data: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Little-endian ``uint32`` values at byte positions ``at`` of ``data``, as int64."""
    if len(at) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.ascontiguousarray(sliding_window_view(data, 4)[at]).view("<u4")[:, 0].astype(np.int64)


def _split(chunk: bytes, offsets: np.ndarray, conn_ids: np.ndarray, times: np.ndarray,
           layout: _Layout | None) -> tuple[np.ndarray, np.ndarray, _Layout]:
    """Where the data of the message records at ``offsets`` of a decompressed ``chunk`` start,
    and how long it is; each record's ``conn`` and ``time`` must equal ``conn_ids`` and
    ``times``. ``layout`` is the header layout read in bulk (the first record's if ``None``).
    Raises :class:`_RecordError` (message, row) for the first record that does not fit."""
    if layout is None:
        try:
            layout = _layout(chunk, *_walk(chunk, int(offsets[0])))
        except _RecordError as exc:
            raise _RecordError(str(exc), 0) from None
    data = np.frombuffer(chunk, dtype=np.uint8)
    fast, conn, time, starts, lengths = _read_bulk(data, offsets, layout)
    for k in np.flatnonzero(~fast).tolist():  # another layout: walked one by one
        try:
            conn[k], time[k], starts[k], lengths[k] = _read_walked(chunk, int(offsets[k]))
        except _RecordError as exc:
            raise _RecordError(str(exc), k) from None
    bad = (conn != conn_ids) | (time != times) | (starts + lengths > len(data))
    if bad.any():
        k = int(np.argmax(bad))
        raise _RecordError(
            f"the record is on connection {conn[k]}, the index says {conn_ids[k]}" if conn[k] != conn_ids[k]
            else f"the record is stamped {time[k]} ns, the index says {times[k]} ns" if time[k] != times[k]
            else f"the message's {lengths[k]} bytes run past the chunk's end", k)
    return starts, lengths, layout


def _read_bulk(data: np.ndarray, offsets: np.ndarray, layout: _Layout) -> tuple[np.ndarray, ...]:
    """Which records at ``offsets`` have ``layout`` (bool mask), and for those their ``conn``,
    ``time`` (ns), data start and data length (int64 arrays over all records; zero elsewhere)."""
    heads = offsets + 4
    fast = heads + layout.size + 4 <= len(data)
    fast[fast] = _u32_at(data, offsets[fast]) == layout.size
    rows = np.flatnonzero(fast)
    if rows.size:
        header = sliding_window_view(data, layout.size)[heads[rows]][:, layout.fixed]
        fast[rows[~(header == layout.expect[layout.fixed]).all(axis=1)]] = False
    rows, heads = np.flatnonzero(fast), heads[fast]
    out = [np.zeros(len(offsets), dtype=np.int64) for _ in range(4)]
    out[0][rows] = _u32_at(data, heads + layout.conn)
    out[1][rows] = _u32_at(data, heads + layout.time) * 1_000_000_000 + _u32_at(data, heads + layout.time + 4)
    out[2][rows] = heads + layout.size + 4
    out[3][rows] = _u32_at(data, heads + layout.size)
    return (fast, *out)


def _read_walked(chunk: bytes, offset: int) -> tuple[int, int, int, int]:
    """``conn``, ``time`` (ns), data start and data length of the record at ``offset``, walked."""
    _, fields, end = _walk(chunk, offset)
    sec, nsec = struct.unpack_from("<II", chunk, fields["time"][0])
    if end + 4 > len(chunk):
        raise _RecordError("the message's data length is cut off")
    return (_U32.unpack_from(chunk, fields["conn"][0])[0], sec * 1_000_000_000 + nsec, end + 4,
            _U32.unpack_from(chunk, end)[0])


def _compact(data: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The messages' bytes and their starts in it: the whole chunk if they fill half of it or
    more, else only theirs, gathered back to back (so a chunk mostly of other topics is not kept)."""
    total = int(lengths.sum())
    if 2 * total >= len(data):
        return data, starts
    piece_starts = np.cumsum(lengths) - lengths
    return data[np.repeat(starts - piece_starts, lengths) + np.arange(total)], piece_starts
