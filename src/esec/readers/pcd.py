"""A small reader (and writer, for tests and conversions) of PCD point-cloud files.

PCD v0.7 (the Point Cloud Library's format): a text header (``VERSION``, ``FIELDS``,
``SIZE``, ``TYPE``, ``COUNT``, ``WIDTH``, ``HEIGHT``, ``VIEWPOINT``, ``POINTS``, ``DATA``)
followed by the points as ``ascii`` rows, ``binary`` little-endian records, or
``binary_compressed``: two little-endian uint32 (compressed and uncompressed size) and an
LZF stream of the fields stored one after the other (column-major). MANIAC's clouds are
organised (``HEIGHT`` > 1: one point per pixel, NaN where the sensor saw nothing).

No package fits both the dependency budget and the platforms (open3d is 380 MB; ``pypcd4``
pulls in pydantic and a compiled LZF module; ``pcd-py`` is small but ships one x86-64 Linux
wheel): spec-notes "Real data". Errors name the file and the header line, field or byte
offset.
"""

from __future__ import annotations

import math
import re
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from esec.bounded import read_bytes
from esec.errors import LimitError, RecordingError, shorten
from esec.fileio import atomic_write_bytes
from esec.limits import Limits, current_limits, raise_hint

__all__ = [
    "ENCODINGS",
    "PointCloud",
    "lzf_compress",
    "lzf_decompress",
    "pcd_bytes",
    "pcd_from_bytes",
    "read_pcd",
    "write_pcd",
]

ENCODINGS: Final = ("ascii", "binary", "binary_compressed")
_KEYS: Final = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT",
                "POINTS", "DATA")
_TYPES: Final[Mapping[tuple[str, int], str]] = {
    ("F", 4): "<f4", ("F", 8): "<f8",
    ("I", 1): "<i1", ("I", 2): "<i2", ("I", 4): "<i4", ("I", 8): "<i8",
    ("U", 1): "<u1", ("U", 2): "<u2", ("U", 4): "<u4", ("U", 8): "<u8",
}
_TYPE_NAMES: Final[Mapping[str, str]] = {
    np.dtype(d).str: f"{t}{s}" for (t, s), d in _TYPES.items()
}


@dataclass(frozen=True, eq=False)
class PointCloud:
    """A PCD cloud: ``fields`` in file order, ``data[name]`` of shape ``(points,)`` or
    ``(points, count)``, the organised ``width`` x ``height`` and the raw header types."""

    fields: tuple[str, ...]
    data: Mapping[str, npt.NDArray[np.generic]]
    width: int
    height: int
    types: tuple[str, ...] = ()
    viewpoint: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    source: str = "<pcd>"
    notes: tuple[str, ...] = ()
    _shape: tuple[int, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_shape", (self.height, self.width))

    @property
    def n_points(self) -> int:
        return self.width * self.height

    def xyz(self) -> npt.NDArray[np.float64]:
        """The ``(points, 3)`` coordinates (NaN rows kept: organised clouds need them)."""
        for name in ("x", "y", "z"):
            if name not in self.data:
                raise RecordingError(self.source, "FIELDS", f"no field {name!r}; expected x y z")
        return np.stack([np.asarray(self.data[a], dtype=np.float64) for a in "xyz"], axis=1)


# --------------------------------------------------------------------------- LZF


def lzf_decompress(data: bytes, size: int, source: str = "<lzf>") -> bytes:
    """Decompress an LZF stream (liblzf's format) of known output ``size``.

    Control byte ``c``: below 32, a literal run of ``c + 1`` bytes; else a back reference
    of length ``(c >> 5) + 2`` (7 means "read one more length byte") at distance
    ``((c & 31) << 8) + next + 1``. Pure Python: about 10 MB/s.
    """
    out = bytearray(size)
    ip = op = 0
    n = len(data)
    while ip < n:
        ctrl = data[ip]
        ip += 1
        if ctrl < 32:
            run = ctrl + 1
            if ip + run > n or op + run > size:
                raise RecordingError(source, f"byte {ip}", "LZF literal run past the end")
            out[op : op + run] = data[ip : ip + run]
            ip += run
            op += run
            continue
        length = ctrl >> 5
        if length == 7:
            if ip >= n:
                raise RecordingError(source, f"byte {ip}", "LZF stream ends inside a reference")
            length += data[ip]
            ip += 1
        if ip >= n:
            raise RecordingError(source, f"byte {ip}", "LZF stream ends inside a reference")
        ref = op - ((ctrl & 0x1F) << 8) - data[ip] - 1
        ip += 1
        length += 2
        if ref < 0 or op + length > size:
            raise RecordingError(source, f"byte {ip}", "LZF back reference out of range")
        if ref + length <= op:
            out[op : op + length] = out[ref : ref + length]
        else:  # overlapping copy: repeats the last bytes, one at a time
            for k in range(length):
                out[op + k] = out[ref + k]
        op += length
    if op != size:
        raise RecordingError(source, "", f"LZF data gives {op} bytes; the header says {size}")
    return bytes(out)


def lzf_compress(data: bytes) -> bytes:
    """A simple LZF compressor (greedy, 3-byte hash of the last position): valid input for
    :func:`lzf_decompress` and for liblzf. Used to write ``binary_compressed`` files."""
    out = bytearray()
    lit = bytearray()
    table: dict[bytes, int] = {}
    i, n = 0, len(data)

    def flush() -> None:
        for k in range(0, len(lit), 32):
            chunk = lit[k : k + 32]
            out.append(len(chunk) - 1)
            out.extend(chunk)
        lit.clear()

    while i < n:
        key = data[i : i + 3]
        ref = table.get(key) if len(key) == 3 else None
        if len(key) == 3:
            table[key] = i
        if ref is not None and 0 < i - ref <= 8192:
            length = 3
            limit = min(n - i, 264)
            while length < limit and data[ref + length] == data[i + length]:
                length += 1
            flush()
            off = i - ref - 1
            stored = length - 2
            if stored < 7:
                out.append((stored << 5) | (off >> 8))
            else:
                out.append((7 << 5) | (off >> 8))
                out.append(stored - 7)
            out.append(off & 0xFF)
            i += length
            continue
        lit.append(data[i])
        i += 1
    flush()
    return bytes(out)


# --------------------------------------------------------------------------- reading

#: Header keys PCL knows; ``COLUMNS`` is the pre-0.7 name of ``FIELDS``.
_KNOWN: Final = frozenset(_KEYS) | {"COLUMNS"}
_HEADER_INT: Final = re.compile(r"[0-9]{1,18}\Z")
_WHITE: Final = re.compile(rb"[ \t\r\f\v]+")
#: What an ascii body may contain: numbers, nan/inf spelled any case, whitespace.
_ASCII_BODY_ODD: Final = re.compile(rb"[^0-9eE.+\-nNaAiIfFtTyY \t\r\n\f\v]")
_INT_TOKEN: Final = re.compile(r"[-+]?[0-9]+\Z")


def _header(raw: bytes, source: str, notes: list[str]) -> tuple[dict[str, list[str]], int]:
    """Header fields and the offset of the data (just after the ``DATA`` line), read as
    PCL reads them: blank lines and comments (any bytes, any encoding: MATLAB writes "\u00ae")
    skipped, unknown keys ignored with a note, tokens split on spaces, tabs and CR."""
    fields: dict[str, list[str]] = {}
    pos = 0
    line_no = 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0:
            raise RecordingError(source, f"line {line_no + 1}", "header ends without DATA")
        line_no += 1
        tokens = _WHITE.split(raw[pos:end].strip(b" \t\r\f\v"))
        pos = end + 1
        if not tokens[0] or tokens[0].startswith(b"#"):
            continue
        try:
            key, *vals = (t.decode("ascii") for t in tokens)
        except UnicodeDecodeError:
            raise RecordingError(
                source, f"line {line_no}", "header line is not ASCII text (only comments may be)"
            ) from None
        if key not in _KNOWN:
            notes.append(f"unknown header field {shorten(key, 30)!r} on line {line_no} ignored")
            continue
        key = "FIELDS" if key == "COLUMNS" else key
        if key in fields:
            raise RecordingError(source, f"line {line_no}", f"a second {key} line")
        fields[key] = vals
        if key == "DATA":
            return fields, pos


def _ints(fields: dict[str, list[str]], key: str, n: int | None, source: str,
          default: list[int] | None = None) -> list[int]:
    vals = fields.get(key)
    if vals is None:
        if default is None:
            raise RecordingError(source, key, "missing from the header")
        return default
    if not all(_HEADER_INT.match(v) for v in vals):
        shown = shorten(" ".join(vals), 40)
        raise RecordingError(source, key, f"expected non-negative integers, got {shown}")
    out = [int(v) for v in vals]
    if n is not None and len(out) != n:
        raise RecordingError(source, key, f"expected {n} values, got {len(out)}")
    return out


def _viewpoint(fields: dict[str, list[str]], source: str) -> tuple[float, ...]:
    vals = fields.get("VIEWPOINT")
    if vals is None:
        return (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    if len(vals) != 7:
        raise RecordingError(source, "VIEWPOINT", f"expected 7 numbers (tx ty tz qw qx qy "
                             f"qz), got {len(vals)} values")
    out: list[float] = []
    for k, v in enumerate(vals):
        try:
            x = float(v) if len(v) <= 40 and "_" not in v else math.nan
        except ValueError:
            x = math.nan
        if not math.isfinite(x):
            raise RecordingError(source, f"VIEWPOINT[{k}]",
                                 f"expected a finite number, got {shorten(v, 30)!r}")
        out.append(x)
    return tuple(out)


def pcd_from_bytes(raw: bytes, source: str = "<pcd>", limits: Limits | None = None
                   ) -> PointCloud:
    """Parse the bytes of a PCD file (errors name the file and the header key, line or
    data row)."""
    lim = limits if limits is not None else current_limits()
    notes: list[str] = []
    fields, start = _header(raw, source, notes)
    names = fields.get("FIELDS")
    if not names:
        raise RecordingError(source, "FIELDS", "missing from the header")
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise RecordingError(source, "FIELDS", f"field {shorten(dup, 30)!r} named twice")
    k = len(names)
    # PCL's defaults for files older than v0.7: every field a 4-byte float, once.
    sizes = _ints(fields, "SIZE", k, source, [4] * k)
    types = fields.get("TYPE", ["F"] * k)
    if len(types) != k:
        raise RecordingError(source, "TYPE", f"expected {k} values, got {len(types)}")
    counts = _ints(fields, "COUNT", k, source, [1] * k)
    if any(c < 1 for c in counts):
        raise RecordingError(source, "COUNT", "expected counts of at least 1")
    points_given = _ints(fields, "POINTS", 1, source, [-1])[0]
    width = _ints(fields, "WIDTH", 1, source, [max(points_given, 0)])[0]
    height = _ints(fields, "HEIGHT", 1, source, [1])[0]
    if height == 0:  # PCL: "no HEIGHT given, setting to 1 (unorganized)"
        height = 1
    points = points_given if points_given >= 0 else width * height
    if points != width * height:
        raise RecordingError(source, "POINTS", f"{points} points but WIDTH x HEIGHT is "
                             f"{width * height}")
    dtypes: list[str] = []
    for name, t, s in zip(names, types, sizes, strict=True):
        if (t, s) not in _TYPES:
            raise RecordingError(source, "TYPE", f"field {shorten(name, 30)!r}: unsupported "
                                 f"type {shorten(t, 10)}{s}")
        dtypes.append(_TYPES[(t, s)])
    view = _viewpoint(fields, source)
    enc = (fields["DATA"] or [""])[0]
    point_bytes = sum(s * c for s, c in zip(sizes, counts, strict=True))
    if point_bytes * points > lim.max_bytes:
        raise LimitError(source, "POINTS", f"{points} points of {point_bytes} bytes are more "
                         f"than the {raise_hint('max_bytes', lim)}")
    body = raw[start:]
    cols: dict[str, npt.NDArray[np.generic]] = {}
    if enc == "ascii":
        cols = _ascii(body, names, dtypes, counts, points, source, lim)
    elif enc == "binary":
        rec = np.dtype([(f"f{i}", d, (c,)) for i, (d, c) in enumerate(zip(dtypes, counts,
                                                                           strict=True))])
        if len(body) < rec.itemsize * points:
            raise RecordingError(source, "DATA", f"binary data has {len(body)} bytes; "
                                 f"{points} points need {rec.itemsize * points}")
        arr = np.frombuffer(body, dtype=rec, count=points)
        for i, name in enumerate(names):
            col = arr[f"f{i}"]
            cols[name] = col[:, 0].copy() if counts[i] == 1 else col.copy()
    elif enc == "binary_compressed":
        if len(body) < 8:
            raise RecordingError(source, "DATA", "binary_compressed data without its sizes")
        csize, usize = struct.unpack("<II", body[:8])
        need = point_bytes * points
        if usize != need:
            raise RecordingError(source, "DATA", f"uncompressed size {usize}; {points} points "
                                 f"need {need}")
        if len(body) < 8 + csize:
            raise RecordingError(source, "DATA", f"compressed data has {len(body) - 8} bytes; "
                                 f"the header says {csize}")
        plain = lzf_decompress(body[8 : 8 + csize], usize, source)
        off = 0
        for name, d, c in zip(names, dtypes, counts, strict=True):
            n_bytes = np.dtype(d).itemsize * c * points
            col = np.frombuffer(plain[off : off + n_bytes], dtype=d).reshape(points, c)
            cols[name] = col[:, 0].copy() if c == 1 else col.copy()
            off += n_bytes
    else:
        raise RecordingError(source, "DATA", f"expected one of {', '.join(ENCODINGS)}, "
                             f"got {shorten(enc, 30)!r}")
    return PointCloud(tuple(names), cols, width, height, tuple(dtypes), view, source,
                      tuple(notes))


def _ascii(body: bytes, names: Sequence[str], dtypes: Sequence[str], counts: Sequence[int],
           points: int, source: str, lim: Limits) -> dict[str, npt.NDArray[np.generic]]:
    """Rows of whitespace-separated values; integer fields are parsed as integers (exact
    up to U8's 2**64 - 1) and range-checked, float fields as floats (``nan`` any case)."""
    odd = _ASCII_BODY_ODD.search(body)
    if odd is not None:
        byte = body[odd.start() : odd.start() + 1]
        raise RecordingError(source, f"DATA row {_row_of(body, odd.start())}",
                             f"unexpected byte {byte!r}; expected numbers")
    text = body.decode("ascii")
    lines = [ln for ln in text.splitlines() if ln.strip()]
    width = sum(counts)
    if len(lines) != points:
        raise RecordingError(source, "DATA", f"{len(lines)} rows of points; POINTS says {points}")
    rows = [ln.split() for ln in lines]
    for r, toks in enumerate(rows):
        if len(toks) != width:
            raise RecordingError(source, f"DATA row {r}",
                                 f"{len(toks)} values; expected {width}")
    longest = max((len(t) for toks in rows for t in toks), default=0)
    if longest > lim.max_number_chars:
        r = next(i for i, toks in enumerate(rows) if any(len(t) == longest for t in toks))
        raise LimitError(source, f"DATA row {r}", f"a value of {longest} characters is longer "
                         f"than the {raise_hint('max_number_chars', lim)}")
    table = np.array(rows, dtype=np.str_).reshape(points, width)
    cols: dict[str, npt.NDArray[np.generic]] = {}
    at = 0
    for name, d, c in zip(names, dtypes, counts, strict=True):
        block = table[:, at : at + c]
        kind = np.dtype(d)
        if kind.kind == "f":
            col = _float_block(block, kind, source, name, at)
        else:
            col = _int_block(block, kind, source, name, at)
        cols[name] = col[:, 0].copy() if c == 1 else col
        at += c
    return cols


def _row_of(body: bytes, pos: int) -> int:
    """The data row (counting non-blank lines from 0) that byte ``pos`` of ``body`` is on."""
    return sum(1 for ln in body[:pos].split(b"\n")[:-1] if ln.strip())


def _float_block(block: npt.NDArray[np.str_], kind: np.dtype[Any], source: str, name: str,
                 at: int) -> npt.NDArray[np.generic]:
    flat = block.ravel().tolist()
    try:
        values = np.array([float(v) for v in flat], dtype=np.float64).reshape(block.shape)
    except ValueError:
        bad = next(i for i, v in enumerate(flat) if not _is_float(v))
        r = bad // block.shape[1]
        raise RecordingError(source, f"DATA row {r}", f"field {shorten(name, 30)!r}: expected "
                             f"a number, got {shorten(flat[bad], 30)!r}") from None
    top = float(np.finfo(kind).max)
    with np.errstate(invalid="ignore"):
        over = np.abs(values) > top
    for r, c in np.argwhere(np.isinf(values)).tolist():
        # "inf" written out is a value (PCL's atof reads it); 1e999 is an overflow.
        over[r, c] = "inf" not in str(block[r, c]).lower()
    if np.any(over):
        r, c = (int(i) for i in np.argwhere(over)[0])
        raise RecordingError(source, f"DATA row {r}", f"field {shorten(name, 30)!r}: "
                             f"{shorten(str(block[r, c]), 30)} is beyond the range of "
                             f"{kind.name}")
    return values.astype(kind)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _int_block(block: npt.NDArray[np.str_], kind: np.dtype[Any], source: str, name: str,
               at: int) -> npt.NDArray[np.generic]:
    flat = block.ravel().tolist()
    info = np.iinfo(kind)
    values: list[int] = []
    for i, v in enumerate(flat):
        if not _INT_TOKEN.match(v):
            r = i // block.shape[1]
            raise RecordingError(source, f"DATA row {r}", f"field {shorten(name, 30)!r} "
                                 f"({_TYPE_NAMES[kind.str]}): expected an integer, got "
                                 f"{shorten(v, 30)!r}")
        x = int(v)
        if not info.min <= x <= info.max:
            r = i // block.shape[1]
            raise RecordingError(source, f"DATA row {r}", f"field {shorten(name, 30)!r} "
                                 f"({_TYPE_NAMES[kind.str]}): {x} is outside "
                                 f"{info.min}..{info.max}")
        values.append(x)
    return np.array(values, dtype=kind).reshape(block.shape)


def read_pcd(path: str | Path, limits: Limits | None = None) -> PointCloud:
    """Read a PCD file (ascii, binary or binary_compressed) of at most ``max_bytes``."""
    lim = limits if limits is not None else current_limits()
    raw = read_bytes(path, lim, gzip=False)
    return pcd_from_bytes(raw, str(path), lim)


# --------------------------------------------------------------------------- writing


def pcd_bytes(
    columns: Mapping[str, npt.ArrayLike], width: int, height: int = 1, encoding: str = "binary"
) -> bytes:
    """A PCD file of ``columns`` (name → ``(points,)`` array, float32 for floats, int32 /
    uint32 as given) in ``encoding``."""
    if encoding not in ENCODINGS:
        raise RecordingError("<pcd>", "DATA", f"expected one of {', '.join(ENCODINGS)}")
    arrays = {k: np.asarray(v) for k, v in columns.items()}
    for k, a in arrays.items():
        if a.dtype.kind == "f":
            arrays[k] = a.astype("<f4")
        elif a.dtype.kind in "iu":
            arrays[k] = a.astype(f"<{a.dtype.kind}4")
    points = width * height
    names = list(arrays)
    kinds = {"f": "F", "i": "I", "u": "U"}
    head = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(names)}\n"
        f"SIZE {' '.join(str(arrays[n].dtype.itemsize) for n in names)}\n"
        f"TYPE {' '.join(kinds[arrays[n].dtype.kind] for n in names)}\n"
        f"COUNT {' '.join('1' for _ in names)}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\n"
        f"DATA {encoding}\n"
    ).encode("ascii")
    if encoding == "ascii":
        rows = np.stack([arrays[n].astype(np.float64) for n in names], axis=1)
        body = "".join(" ".join(f"{v:.9g}" for v in row) + "\n" for row in rows).encode()
        return head + body
    if encoding == "binary":
        rec = np.empty(points, dtype=[(n, arrays[n].dtype) for n in names])
        for n in names:
            rec[n] = arrays[n]
        return head + rec.tobytes()
    plain = b"".join(arrays[n].tobytes() for n in names)
    packed = lzf_compress(plain)
    return head + struct.pack("<II", len(packed), len(plain)) + packed


def write_pcd(path: str | Path, columns: Mapping[str, npt.ArrayLike], width: int,
              height: int = 1, encoding: str = "binary") -> None:
    """Write a PCD file atomically (:func:`pcd_bytes`)."""
    atomic_write_bytes(path, pcd_bytes(columns, width, height, encoding))
