"""Serialised ``tf2_msgs/TFMessage`` (and ROS 1 ``tf/tfMessage``) decoded in bulk, without ROS.

Both message types share one definition (``geometry_msgs/TransformStamped[] transforms``), so
both read the same way: ROS 1 serialisation (little-endian, packed: ``uint32`` count, then per
transform ``uint32 seq``, ``uint32`` seconds and nanoseconds, length-prefixed ``frame_id`` and
``child_frame_id``, seven ``float64``: translation x y z, rotation x y z w), or ROS 2 CDR (a
4-byte encapsulation header saying the byte order, ``int32`` seconds, ``uint32`` nanoseconds,
NUL-terminated strings, each field aligned to its size from the end of the header).

Messages of a topic repeat one layout: the same frames, so the same offsets. :func:`decode`
walks one message of each layout in Python, then reads every message that has the same bytes
outside its stamps and numbers through strided NumPy views, so the cost per message is a few
array operations, not a deserialisation. Messages that fit no layout are walked one by one.
:func:`decode_packed` does the same for messages that lie at given offsets of one buffer (a
ROS 1 bag's chunks, :mod:`base_placement.ros.bag1_chunks`), with no bytes object per message.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from base_placement.ros.convert import MessageError
from base_placement.ros.tf import TransformSamples

#: MD5 of the ROS 1 definition shared by ``tf2_msgs/TFMessage`` and ``tf/tfMessage``.
ROS1_TF_MD5 = "94810edda583a504dfda3829e70d7eec"
#: Distinct layouts tried per message length before walking the rest one by one.
MAX_LAYOUTS = 32
_NUMBERS = 56  # seven float64


class TfDecodeError(MessageError):
    """A serialised TFMessage is malformed; ``index`` is the message's position in the input."""

    def __init__(self, message: str, index: int) -> None:
        super().__init__(message)
        self.index = index


@dataclass(frozen=True)
class _Layout:
    """Where one message's fields are: per transform, the frames and the stamp/number offsets."""

    names: tuple[tuple[str, str], ...]  # (parent, child) per transform
    sec: tuple[int, ...]
    numbers: tuple[int, ...]
    fixed: np.ndarray                   # bool per byte: must equal for another message to share it
    order: str                          # "<" or ">"


def _walk(raw: bytes, cdr: bool) -> _Layout:
    """The layout of one serialised message (raises :class:`MessageError` if malformed)."""
    view = memoryview(raw)
    order, base = "<", 0
    if cdr:
        if len(raw) < 8 or raw[0] != 0 or raw[1] not in (0, 1):
            raise MessageError("TFMessage is not plain CDR (bad encapsulation header)")
        order, base = ("<" if raw[1] == 1 else ">"), 4
    u32 = struct.Struct(order + "I")

    def take(pos: int, size: int, what: str) -> int:
        if pos + size > len(raw):
            raise MessageError(f"TFMessage is truncated at {what} ({len(raw)} bytes)")
        return pos + size

    def align(pos: int, size: int) -> int:
        return pos + (-(pos - base)) % size if cdr else pos

    def string(pos: int, what: str) -> tuple[str, int]:
        pos = align(pos, 4)
        take(pos, 4, what)
        (n,) = u32.unpack_from(view, pos)
        end = take(pos + 4, n, what)
        data = raw[pos + 4:end - 1 if cdr and n else end]
        try:
            return data.decode(), end
        except UnicodeDecodeError:
            raise MessageError(f"TFMessage {what} is not UTF-8") from None

    take(base, 4, "the transform count")
    (count,) = u32.unpack_from(view, base)
    if count * (76 if not cdr else 72) > len(raw):
        raise MessageError(f"TFMessage claims {count} transforms in {len(raw)} bytes")
    fixed = np.ones(len(raw), dtype=bool)
    names, secs, numbers = [], [], []
    pos = base + 4
    for k in range(count):
        what = f"transforms[{k}]"
        pos = align(pos, 4)
        stamp_at = pos + (4 if not cdr else 0)  # ROS 1 has a uint32 seq first
        pos = take(stamp_at, 8, f"{what}.header")
        fixed[stamp_at - (4 if not cdr else 0):pos] = False
        parent, pos = string(pos, f"{what}.header.frame_id")
        child, pos = string(pos, f"{what}.child_frame_id")
        pos = align(pos, 8)
        numbers_at, pos = pos, take(pos, _NUMBERS, f"{what}.transform")
        fixed[numbers_at:pos] = False
        names.append((parent.lstrip("/"), child.lstrip("/")))
        secs.append(stamp_at)
        numbers.append(numbers_at)
    if not cdr and pos != len(raw):
        raise MessageError(f"TFMessage has {len(raw) - pos} bytes after its {count} transforms")
    fixed[pos:] = False  # CDR padding
    return _Layout(tuple(names), tuple(secs), tuple(numbers), fixed, order)


def _read(rows: np.ndarray, layout: _Layout, cdr: bool) -> tuple[np.ndarray, np.ndarray]:
    """Stamps (M, T) ns and numbers (M, T, 7) of ``rows`` (M messages x L bytes) in ``layout``."""
    buf = np.ascontiguousarray(rows)
    m, length = buf.shape
    sec_type = np.dtype(layout.order + ("i4" if cdr else "u4"))
    nsec_type, f8 = np.dtype(layout.order + "u4"), np.dtype(layout.order + "f8")
    stamps = np.empty((m, len(layout.sec)), dtype=np.int64)
    numbers = np.empty((m, len(layout.sec), 7))
    for k, (s, n) in enumerate(zip(layout.sec, layout.numbers)):
        sec = np.ndarray((m,), sec_type, buf, s, (length,)).astype(np.int64)
        nsec = np.ndarray((m,), nsec_type, buf, s + 4, (length,)).astype(np.int64)
        stamps[:, k] = sec * 1_000_000_000 + nsec
        numbers[:, k] = np.ndarray((m, 7), f8, buf, n, (length, 8))
    return stamps, numbers


def decode(raws: Sequence[bytes], static: Sequence[bool], *,
           cdr: bool) -> tuple[TransformSamples, np.ndarray]:
    """Every transform of the serialised messages ``raws`` (ROS 2 CDR if ``cdr``, else ROS 1),
    in order, and the number of transforms in each message; ``static[i]`` says whether message
    ``i`` came from ``/tf_static``.

    Raises :class:`TfDecodeError` for the first malformed message met.
    """
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=len(raws))
    data = np.frombuffer(b"".join(raws), dtype=np.uint8)
    return decode_packed(data, np.cumsum(lengths) - lengths, lengths, static, cdr=cdr)


def _rows(data: np.ndarray, starts: np.ndarray, length: int) -> np.ndarray:
    """(M, length) bytes: row ``k`` is ``data[starts[k]:starts[k] + length]`` (rows of a
    sliding-window view, so NumPy copies whole rows, not byte by byte)."""
    if length == 0:
        return np.zeros((len(starts), 0), dtype=np.uint8)
    return sliding_window_view(data, length)[starts]


def decode_packed(data: np.ndarray, offsets: np.ndarray, lengths: np.ndarray,
                  static: Sequence[bool], *, cdr: bool) -> tuple[TransformSamples, np.ndarray]:
    """:func:`decode` of messages held in one buffer: message ``i`` is
    ``data[offsets[i]:offsets[i] + lengths[i]]`` (``data`` a uint8 array, ``offsets`` and
    ``lengths`` int arrays in message order; the messages may lie anywhere in ``data``)."""
    data = np.asarray(data, dtype=np.uint8)
    offsets, lengths = np.asarray(offsets, dtype=np.int64), np.asarray(lengths, dtype=np.int64)
    frames: dict[str, int] = {}
    pieces: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def emit(messages: np.ndarray, layout: _Layout, stamps: np.ndarray, numbers: np.ndarray) -> None:
        pairs = np.array([[frames.setdefault(p, len(frames)), frames.setdefault(c, len(frames))]
                          for p, c in layout.names], dtype=np.int64).reshape(-1, 2)
        t = len(layout.names)
        pieces.append((np.repeat(messages, t), np.tile(np.arange(t), len(messages)),
                       np.tile(pairs, (len(messages), 1)), stamps.reshape(-1), numbers.reshape(-1, 7)))

    def walk(i: int) -> _Layout:
        try:
            return _walk(data[offsets[i]:offsets[i] + lengths[i]].tobytes(), cdr)
        except MessageError as exc:
            raise TfDecodeError(str(exc), i) from None

    for length in np.unique(lengths):
        members = np.flatnonzero(lengths == length)
        rows = _rows(data, offsets[members], int(length))
        left = np.arange(len(members))
        for _ in range(MAX_LAYOUTS):
            if left.size == 0:
                break
            layout = walk(int(members[left[0]]))
            same = (rows[left][:, layout.fixed] == rows[left[0], layout.fixed]).all(axis=1)
            emit(members[left[same]], layout, *_read(rows[left[same]], layout, cdr))
            left = left[~same]
        for j in left:  # more layouts of this length than worth grouping: one by one
            layout = walk(int(members[j]))
            emit(members[j:j + 1], layout, *_read(rows[j:j + 1], layout, cdr))

    if not pieces:
        empty = np.zeros(0, dtype=np.int64)
        return (TransformSamples((), empty, empty, empty, np.zeros((0, 3)), np.zeros((0, 4)),
                                 np.zeros(0, dtype=bool)), np.zeros(len(lengths), dtype=np.int64))
    message, index, pairs, stamps, numbers = (np.concatenate(p) for p in zip(*pieces))
    counts = np.bincount(message, minlength=len(lengths))
    order = np.empty(len(message), dtype=np.int64)  # back into message order, then field order
    order[(np.cumsum(counts) - counts)[message] + index] = np.arange(len(message))
    numbers = numbers[order]
    samples = TransformSamples(tuple(frames), pairs[order, 0], pairs[order, 1], stamps[order],
                               numbers[:, :3], numbers[:, 3:],
                               np.asarray(static, dtype=bool)[message[order]])
    return samples, counts
