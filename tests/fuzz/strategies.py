"""Hypothesis strategies for everything a user hands the CLI: map YAML and images, clouds
(PLY, PCD, NPY), planner configs and flag values. Each mixes valid, borderline and broken input
so that both the happy path and every refusal get exercised."""

from __future__ import annotations

import io
import struct

import numpy as np
import yaml
from hypothesis import strategies as st
from PIL import Image

# -- scalar values as YAML (or a caller) might hold them ----------------------------------------
odd_floats = st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 2.2250738585072014e-308, 1e300, -1e300, 1.7976931348623157e308,
                              float("nan"), float("inf"), float("-inf")])
huge_ints = st.sampled_from([2**63, -(2**63) - 1, 10**400, -(10**400), 2**1024])
plain_numbers = st.one_of(st.floats(-10, 10, allow_nan=False), st.integers(-5, 200))
yaml_scalars = st.one_of(
    plain_numbers, odd_floats, huge_ints, st.booleans(), st.none(),
    st.sampled_from(["5e-1", "1e3", "abc", "", "true", "false", "maybe", "yes", "no", "0.5",
                     "[x]", "[bold]y[/bold]", "\u00e9", "nan", ".inf"]),
    st.text(max_size=8),
)
yaml_values = st.one_of(yaml_scalars, st.lists(yaml_scalars, max_size=4),
                        st.dictionaries(st.text(max_size=4), yaml_scalars, max_size=2))


def _dump(value) -> str:
    try:
        return yaml.safe_dump(value, allow_unicode=True)
    except (yaml.YAMLError, OverflowError, ValueError):
        return "{}"


# -- images --------------------------------------------------------------------------------------
def _pgm(draw) -> bytes:
    width = draw(st.sampled_from([0, 1, 3, 8, 30000]))
    height = draw(st.sampled_from([0, 1, 2, 8, 30000]))
    maxval = draw(st.sampled_from([0, 1, 100, 255, 256, 65535, 70000]))
    ascii_ = draw(st.booleans())
    n = min(width * height, 64)
    values = draw(st.lists(st.integers(0, 300), min_size=0, max_size=n)) if n else []
    header = f"{'P2' if ascii_ else 'P5'}\n{width} {height}\n{maxval}\n".encode()
    if ascii_:
        body = " ".join(map(str, values)).encode()
    else:
        body = bytes(v % 256 for v in values)
    return header + body


def _png(draw) -> bytes:
    shape = draw(st.sampled_from([(1, 1), (4, 6), (10, 10)]))
    mode = draw(st.sampled_from(["L", "RGB", "RGBA", "I;16", "1", "P"]))
    arr = np.asarray(draw(st.lists(st.integers(0, 255), min_size=shape[0] * shape[1],
                                   max_size=shape[0] * shape[1])), dtype=np.uint8).reshape(shape)
    img = Image.fromarray(arr).convert(mode) if mode != "I;16" else Image.fromarray(
        arr.astype(np.uint16) * 200)
    buf = io.BytesIO()
    img.save(buf, format="PNG")
    data = buf.getvalue()
    if draw(st.booleans()):
        data = data[: draw(st.integers(0, len(data)))]
    return data


@st.composite
def image_bytes(draw) -> bytes:
    """A map image: PGM (P2/P5, odd headers), PNG (some truncated) or random bytes."""
    kind = draw(st.sampled_from(["pgm", "png", "random"]))
    if kind == "pgm":
        return _pgm(draw)
    if kind == "png":
        return _png(draw)
    return draw(st.binary(max_size=64))


@st.composite
def map_yaml(draw, image_name: str) -> bytes:
    """A map_server YAML document (mostly well-formed, with fuzzed values), or raw bytes."""
    if draw(st.integers(0, 9)) == 0:
        return draw(st.binary(max_size=64))
    meta = {"image": image_name, "resolution": 0.05, "origin": [0.0, 0.0, 0.0],
            "occupied_thresh": 0.65, "free_thresh": 0.196, "negate": 0}
    for key in draw(st.lists(st.sampled_from(sorted(meta) + ["mode"]), max_size=3, unique=True)):
        if draw(st.booleans()):
            meta.pop(key, None)
        elif key == "origin":
            meta[key] = draw(st.one_of(st.lists(yaml_scalars, min_size=0, max_size=4), yaml_scalars))
        elif key == "mode":
            meta[key] = draw(st.one_of(st.sampled_from(["trinary", "scale", "raw"]), yaml_scalars))
        elif key == "image":
            meta[key] = draw(st.one_of(st.sampled_from([image_name, "missing.pgm", ".", "[x].pgm", ""]),
                                       yaml_scalars))
        else:
            meta[key] = draw(yaml_values)
    text = _dump(meta)
    if draw(st.integers(0, 5)) == 0:  # a YAML 1.2 float, as people write them
        text = text.replace("0.05", "5e-2")
    return text.encode()


# -- clouds --------------------------------------------------------------------------------------
_PLY_TYPES = {"float": "f4", "double": "f8", "int": "i4", "uchar": "u1", "short": "i2"}


@st.composite
def ply_bytes(draw) -> bytes:
    """A PLY file: a header (counts, formats, properties fuzzed) and a body that may not match."""
    fmt = draw(st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian", "bogus"]))
    props = draw(st.lists(st.sampled_from(["x", "y", "z", "nx", "red"]), min_size=0, max_size=5,
                          unique=True))
    if draw(st.booleans()):
        props = ["x", "y", "z"] + [p for p in props if p not in "xyz"]
    types = [draw(st.sampled_from(sorted(_PLY_TYPES))) for _ in props]
    n = draw(st.integers(0, 6))
    declared = draw(st.sampled_from([n, n, n, n + 1, 100, 0]))
    header = [b"ply", f"format {fmt} 1.0".encode()]
    if draw(st.integers(0, 6)) == 0:
        header.append(b"element face 0\nproperty list uchar int vertex_indices")
    header.append(f"element vertex {declared}".encode())
    header += [f"property {t} {p}".encode() for p, t in zip(props, types)]
    header.append(b"end_header")
    head = b"\n".join(header) + b"\n"
    values = np.asarray(draw(st.lists(st.one_of(st.floats(-5, 5), odd_floats),
                                      min_size=n * len(props), max_size=n * len(props))))
    if fmt == "ascii":
        rows = values.reshape(n, len(props)) if props else np.zeros((n, 0))
        body = "".join(" ".join(repr(float(v)) for v in row) + "\n" for row in rows).encode()
        if draw(st.integers(0, 4)) == 0:
            body = draw(st.sampled_from([b"foo bar baz\n", b"1 2\n", b"1 2 3 4 5 6 7\n", b""]))
    else:
        order = ">" if fmt == "binary_big_endian" else "<"
        dtype = np.dtype([(p, order + _PLY_TYPES[t]) for p, t in zip(props, types)]) if props else None
        if dtype is not None and n:
            rec = np.zeros(n, dtype=dtype)
            for i, p in enumerate(props):
                with np.errstate(invalid="ignore", over="ignore"):
                    rec[p] = np.nan_to_num(values.reshape(n, len(props))[:, i]).astype(dtype[p])
            body = rec.tobytes()
        else:
            body = b""
        if draw(st.booleans()):
            body = body[: draw(st.integers(0, len(body)))]
    if draw(st.integers(0, 8)) == 0:
        return draw(st.binary(max_size=48))
    return head + body


@st.composite
def pcd_bytes(draw) -> bytes:
    """A PCD file with fuzzed FIELDS/SIZE/TYPE/POINTS/DATA and a body that may not match."""
    fields = draw(st.lists(st.sampled_from(["x", "y", "z", "rgb", "intensity"]), max_size=5, unique=True))
    if draw(st.booleans()):
        fields = ["x", "y", "z"] + [f for f in fields if f not in "xyz"]
    kinds = [draw(st.sampled_from([("F", 4), ("F", 8), ("U", 1), ("I", 2), ("X", 3)])) for _ in fields]
    n = draw(st.integers(0, 5))
    declared = draw(st.sampled_from([n, n, n + 2, 1000]))
    data = draw(st.sampled_from(["ascii", "binary", "binary_compressed", "weird"]))
    lines = ["# .PCD v0.7", "VERSION 0.7", "FIELDS " + " ".join(fields),
             "SIZE " + " ".join(str(k[1]) for k in kinds), "TYPE " + " ".join(k[0] for k in kinds),
             "COUNT " + " ".join("1" for _ in fields), f"WIDTH {declared}", "HEIGHT 1",
             "VIEWPOINT 0 0 0 1 0 0 0", f"POINTS {declared}", f"DATA {data}"]
    if draw(st.integers(0, 6)) == 0:
        lines.pop(draw(st.integers(0, len(lines) - 1)))
    head = ("\n".join(lines) + "\n").encode()
    values = draw(st.lists(st.floats(-5, 5), min_size=n * len(fields), max_size=n * len(fields)))
    if data == "ascii":
        body = "".join(" ".join(f"{v:.3f}" for v in values[i * len(fields):(i + 1) * len(fields)]) + "\n"
                       for i in range(n)).encode()
    else:
        body = b"".join(struct.pack("<f", v) for v in values)
        if draw(st.booleans()):
            body = body[: draw(st.integers(0, len(body)))]
    return head + body


@st.composite
def npy_bytes(draw) -> bytes:
    """A .npy file: arrays of odd shapes and dtypes, truncated files or random bytes."""
    kind = draw(st.integers(0, 5))
    if kind == 0:
        return draw(st.binary(max_size=64))
    shape = draw(st.sampled_from([(0, 3), (5, 3), (4, 2), (3,), (2, 3, 1), (), (1, 3)]))
    dtype = draw(st.sampled_from(["f8", "f4", "i4", "u1", "c16", "?", "f2", "U3", "V8"]))
    arr = np.zeros(shape, dtype=dtype)
    if arr.size and np.issubdtype(arr.dtype, np.floating):
        with np.errstate(over="ignore", invalid="ignore"):
            arr.flat[: min(arr.size, 3)] = draw(st.lists(st.one_of(st.floats(-3, 3), odd_floats),
                                                         min_size=min(arr.size, 3), max_size=min(arr.size, 3)))
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    data = buf.getvalue()
    if kind == 1:
        data = data[: draw(st.integers(0, len(data)))]
    return data


# -- configs and flags ---------------------------------------------------------------------------
PARAM_KEYS = ("robot_radius", "footprint_padding", "robot_height", "d_min", "d_max", "k_obs",
              "angle_step", "floor_clearance", "surface_clearance", "unknown_is_free", "distance_step",
              "own_margin")


@st.composite
def param_values(draw) -> dict:
    """A mapping of planner parameters: known keys with fuzzed values, sometimes unknown keys."""
    keys = draw(st.lists(st.sampled_from(PARAM_KEYS + ("radius", "1", "")), max_size=4, unique=True))
    return {k: draw(st.one_of(yaml_values, plain_numbers, st.floats(1e-9, 1e4))) for k in keys}


@st.composite
def config_bytes(draw) -> bytes:
    if draw(st.integers(0, 9)) == 0:
        return draw(st.binary(max_size=48))
    if draw(st.integers(0, 9)) == 0:
        return draw(st.sampled_from([b"- a\n", b"", b"a: [\n", b"1: 2\n", b"d_min: 5e-1\n"]))
    return _dump(draw(param_values())).encode()


flag_number = st.one_of(
    st.floats(-3, 3, allow_nan=False).map(repr),
    st.integers(-3, 20).map(str),
    st.sampled_from(["nan", "inf", "-inf", "1e300", "2e300", "1e400", "-0", "1e-7", "1e-300",
                     "99999999999999999999999", "abc", "", "0x10", "1_0", "[x]", "--json"]),
)
