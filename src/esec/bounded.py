"""Bounded reading: the bytes of an input file and its JSON, within the named
:class:`~esec.limits.Limits`, with every refusal one error naming the file and the place.

Every reader goes through here: :func:`read_bytes` (gzip streamed through a decompressor
that stops at ``max_bytes``: a 1 MB bomb never becomes a 1 GiB buffer), :func:`load_json`
(UTF-8 with an optional byte-order mark; nesting measured before parsing, so 5,000 levels
are refused with their line and column instead of a RecursionError; number literals
longer than ``max_number_chars``, NaN/Infinity, repeated keys and lone surrogates found
with their JSON path, first in document order) and :func:`check_magnitude` (finite
coordinates above ``max_coordinate`` refused where they stand).
"""

from __future__ import annotations

import json
import os
import re
import sys
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from esec.errors import LimitError, RecordingError, shorten
from esec.limits import Limits, current_limits, raise_hint

__all__ = [
    "DupDict",
    "LongNumber",
    "NonFinite",
    "check_magnitude",
    "frame_gaps",
    "json_key",
    "load_json",
    "read_bytes",
]

_GZIP_MAGIC: Final = b"\x1f\x8b"
_BOM: Final = b"\xef\xbb\xbf"
_CHUNK: Final = 1 << 20
_PLAIN_KEY: Final = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*\Z")
_SURROGATE_ESCAPE: Final = re.compile(rb"\\u[dD][89a-fA-F]")
_SURROGATE: Final = re.compile("[\ud800-\udfff]")
_QUOTE, _OPEN, _CLOSE, _BACKSLASH = 1, 2, 3, 4


def _table(marks: dict[bytes, int]) -> bytes:
    table = bytearray(256)
    for chars, value in marks.items():
        for c in chars:
            table[c] = value
    return bytes(table)


#: ``bytes.translate`` tables: the bytes that matter for nesting, and number characters.
_MARKS: Final = _table({b'"': _QUOTE, b"[{": _OPEN, b"]}": _CLOSE, b"\\": _BACKSLASH})
_NUMBER_MARKS: Final = _table({b"-+0123456789.eE": 1})
_NOT_STRUCTURE: Final = bytes(c for c in range(256) if c not in b'"[]{}')
_STEPS: Final = _table({b"[{": 1, b"]}": 255})  # 255 is -1 as int8


# --------------------------------------------------------------------------- bytes


def _open_error(file: str, exc: OSError) -> RecordingError:
    if isinstance(exc, FileNotFoundError):
        return RecordingError(file, "", "no such file")
    if isinstance(exc, IsADirectoryError):
        return RecordingError(file, "", "is a directory; expected a file")
    if isinstance(exc, PermissionError):
        return RecordingError(file, "", "permission denied")
    return RecordingError(file, "", f"cannot read: {exc.strerror or exc}")


def read_bytes(path: str | os.PathLike[str], limits: Limits | None = None,
               gzip: bool | None = None) -> bytes:
    """The bytes of ``path``, gunzipped when ``gzip`` (default: the name ends in ``.gz``),
    at most ``max_bytes`` of them either way; more is a :class:`LimitError`."""
    lim = limits if limits is not None else current_limits()
    file = str(path)
    p = Path(path)
    unzip = p.name.endswith(".gz") if gzip is None else gzip
    try:
        with p.open("rb") as fh:
            if not unzip:
                return _read_plain(fh, file, lim)
            return _gunzip(fh, file, lim)
    except OSError as exc:
        raise _open_error(file, exc) from None


def _read_plain(fh: Any, file: str, lim: Limits) -> bytes:
    # Sized by the file, not by the limit: read(max_bytes + 1) would reserve 256 MiB.
    size = os.fstat(fh.fileno()).st_size
    if size > lim.max_bytes:
        raise LimitError(file, "", f"larger than the {raise_hint('max_bytes', lim)}")
    parts: list[bytes] = []
    total = 0
    while chunk := fh.read(max(size + 1, _CHUNK) if not parts else _CHUNK):
        parts.append(chunk)
        total += len(chunk)
        if total > lim.max_bytes:  # a file that grows while read, or a pipe
            raise LimitError(file, "", f"larger than the {raise_hint('max_bytes', lim)}")
    return b"".join(parts)


def _gunzip(fh: Any, file: str, lim: Limits) -> bytes:
    """Stream-decompress every gzip member of ``fh``, stopping at ``max_bytes``."""
    out = bytearray()
    dec = zlib.decompressobj(wbits=31)
    started = False
    read = 0

    def bad(why: str) -> RecordingError:
        return RecordingError(file, "", f"not a valid gzip file (the name ends in .gz): {why}")

    while True:
        chunk = fh.read(_CHUNK)
        read += len(chunk)
        if read > lim.max_bytes:
            raise LimitError(file, "", f"larger than the {raise_hint('max_bytes', lim)}")
        if not chunk:
            break
        data = chunk
        while True:
            if not started:
                if not data:
                    break
                if not data.startswith(_GZIP_MAGIC[: len(data)]):
                    raise bad("Not a gzipped file")
                started = True
            # Output in pieces of 1 MiB: a bomb never holds more than max_bytes + 1 MiB.
            cap = min(lim.max_bytes - len(out) + 1, _CHUNK)
            try:
                part = dec.decompress(data, cap)
            except zlib.error as exc:
                raise bad(str(exc)) from None
            out += part
            if len(out) > lim.max_bytes:
                raise LimitError(
                    file, "", f"decompresses to more than the {raise_hint('max_bytes', lim)}"
                )
            if dec.eof:
                data = dec.unused_data
                dec = zlib.decompressobj(wbits=31)
                started = False
                if data.strip(b"\x00") == b"":
                    break  # zero padding after the last member, as gzip allows
                continue
            data = dec.unconsumed_tail
            if not data and len(part) < cap:
                break  # all input consumed and no output pending: read on
    if started:
        raise bad("Compressed file ended before the end-of-stream marker was reached")
    if read == 0:
        raise bad("empty file")
    return bytes(out)


# --------------------------------------------------------------------------- JSON


class NonFinite:
    """What the parser gives for a NaN/Infinity literal, so the reader can name its path."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


class LongNumber:
    """A number literal longer than ``max_number_chars`` (kept as text, never converted:
    ``int()`` of 5,000 digits is refused by Python, and slow below that limit)."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return shorten(self.text, 30)


class DupDict(dict[str, Any]):
    """A JSON object that had a repeated key (a parser would keep only the last)."""

    dup: str = ""


def json_key(base: str, key: str) -> str:
    """JSON path of ``base``'s member ``key``: ``a.b`` or ``a["odd key"]``."""
    if _PLAIN_KEY.match(key):
        return f"{base}.{key}" if base else key
    return f"{base}[{json.dumps(key)}]"


def _line_col(raw: bytes, pos: int) -> str:
    line_start = raw.rfind(b"\n", 0, pos) + 1
    line = raw.count(b"\n", 0, pos) + 1
    col = len(raw[line_start:pos].decode("utf-8", errors="replace")) + 1
    return f"line {line}, column {col}"


def _too_deep_at(raw: bytes, max_depth: int) -> int | None:
    """Byte offset of the first bracket that opens level ``max_depth + 1``, or ``None``.

    Vectorised over the bytes: brackets inside strings do not count (a quote is a string
    delimiter unless an odd run of backslashes precedes it; UTF-8 continuation bytes are
    never ASCII, so scanning bytes is safe). ``bytes.translate`` marks the few bytes that
    matter at C speed; numpy works on those alone."""
    if _depth(raw) <= max_depth:
        return None
    marks = np.frombuffer(raw.translate(_MARKS), dtype=np.uint8)
    at = np.flatnonzero(marks)
    kind = marks[at]
    quotes = at[kind == _QUOTE]
    if quotes.size:
        maybe = quotes[(quotes > 0) & (marks[np.maximum(quotes - 1, 0)] == _BACKSLASH)]
        escaped: list[int] = []
        for q in maybe.tolist():
            k = q - 1
            while k >= 0 and raw[k] == 0x5C:
                k -= 1
            if (q - 1 - k) % 2 == 1:
                escaped.append(q)
        if escaped:
            quotes = np.setdiff1d(quotes, np.asarray(escaped, dtype=quotes.dtype))
    is_bracket = (kind == _OPEN) | (kind == _CLOSE)
    brackets, bkind = at[is_bracket], kind[is_bracket]
    outside = np.searchsorted(quotes, brackets) % 2 == 0
    depth = np.cumsum(np.where(bkind[outside] == _OPEN, 1, -1))
    over = np.flatnonzero(depth > max_depth)
    return int(brackets[outside][over[0]]) if over.size else None


_ESCAPE: Final = re.compile(rb"\\.", re.DOTALL)


def _depth(raw: bytes) -> int:
    """The nesting depth of a JSON text, quickly: escape pairs dropped, then every byte
    but quotes and brackets (C speed); a bracket after an odd number of quotes is inside
    a string."""
    text = _ESCAPE.sub(b"", raw) if b"\\" in raw else raw
    text = text.translate(None, _NOT_STRUCTURE)
    if not text:
        return 0
    steps = np.frombuffer(text.translate(_STEPS), dtype=np.int8).astype(np.int64)
    inside = np.cumsum(np.frombuffer(text, dtype=np.uint8) == ord('"')) % 2 == 1
    steps[inside] = 0
    return int(np.cumsum(steps).max())


def _number_run_over(raw: bytes, n: int) -> bool:
    """Whether ``raw`` has a run of more than ``n`` number characters (one C-speed
    substring search over a translated copy; a regex for such runs takes seconds)."""
    return raw.translate(_NUMBER_MARKS).find(b"\x01" * (n + 1)) >= 0


def load_json(raw: bytes, file: str, limits: Limits | None = None,
              expected: str = "JSON") -> Any:
    """Parse ``raw`` (UTF-8, optional BOM) within ``limits``; a document with NaN/Infinity,
    a repeated key, a too long number literal or a lone surrogate is refused at the first
    such place in document order (its JSON path), nesting beyond ``max_depth`` at its
    line and column, bad syntax at its line and column."""
    lim = limits if limits is not None else current_limits()
    if raw.startswith(_BOM):
        raw = raw[len(_BOM):]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        hint = "; it looks gzip-compressed: name it .json.gz" if raw[:2] == _GZIP_MAGIC else ""
        raise RecordingError(file, f"byte {exc.start}", f"not UTF-8 text{hint}") from None
    if not text.strip():
        raise RecordingError(file, "", f"empty file; expected {expected}")
    deep = _too_deep_at(raw, lim.max_depth)
    if deep is not None:
        raise LimitError(file, _line_col(raw, deep),
                         f"nested deeper than the {raise_hint('max_depth', lim)}")
    flags: list[str] = []

    def constant(name: str) -> NonFinite:
        flags.append("nonfinite")
        return NonFinite(name)

    def pairs_hook(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        d = dict(pairs)
        if len(d) == len(pairs):
            return d
        dd = DupDict(d)
        seen: set[str] = set()
        for k, _ in pairs:
            if k in seen:
                dd.dup = k
                break
            seen.add(k)
        flags.append("dup")
        return dd

    hooks: dict[str, Any] = {}
    n = lim.max_number_chars
    int_digits = sys.get_int_max_str_digits() or sys.maxsize
    if _number_run_over(raw, min(n, int_digits)):
        # Only then pay for a Python call per number (the common file has none so long).

        def parse_int(s: str) -> int | LongNumber:
            if len(s) > n or len(s) > int_digits:
                flags.append("long")
                return LongNumber(s)
            return int(s)

        def parse_float(s: str) -> float | LongNumber:
            if len(s) > n:
                flags.append("long")
                return LongNumber(s)
            return float(s)

        hooks = {"parse_int": parse_int, "parse_float": parse_float}
    if _SURROGATE_ESCAPE.search(raw):
        flags.append("surrogate")
    try:
        doc = json.loads(text, parse_constant=constant, object_pairs_hook=pairs_hook, **hooks)
    except json.JSONDecodeError as exc:
        # An error at the very end of the text means the document stops early: say so,
        # since "Expecting ',' delimiter" does not suggest a truncated file.
        ends = not text[exc.pos:].strip() or exc.msg.startswith("Unterminated string")
        # json's "Unterminated string starting at" leaves its place to the line and column.
        msg = ("a string that begins here is never closed"
               if exc.msg.startswith("Unterminated string") else exc.msg)
        if exc.pos == 0 and not ends:
            msg += (" (not a JSON document; recordings of other layouts are read with"
                    " --from, as in `esec convert --from kit-bimanual`)")
        what = f"the file ends before the JSON does (truncated?): {msg}" if ends else msg
        raise RecordingError(
            file, f"line {exc.lineno}, column {exc.colno}", f"invalid JSON: {what}"
        ) from None
    except RecursionError:  # only when max_depth was raised beyond what Python can parse
        raise LimitError(file, "", "invalid JSON: nested too deeply for the parser") from None
    if flags:
        _raise_first_oddity(doc, file, lim, "surrogate" in flags)
    return doc


def _oddity(value: Any, surrogates: bool) -> str | None:
    if isinstance(value, NonFinite):
        return f"expected a finite number, got {value.text} (not allowed in JSON)"
    if isinstance(value, LongNumber):
        return ""
    if isinstance(value, DupDict):
        return f"duplicate key {json.dumps(shorten(value.dup, 40))} in one JSON object"
    if surrogates and isinstance(value, str) and _SURROGATE.search(value):
        return _surrogate_message(value)
    return None


def _surrogate_message(text: str) -> str:
    m = _SURROGATE.search(text)
    assert m is not None
    return (f"a lone surrogate \\u{ord(m.group()):04x} in a string; expected valid Unicode "
            "text (escape pairs such as \\ud83d\\ude00 are fine)")


def _raise_first_oddity(doc: Any, file: str, lim: Limits, surrogates: bool) -> None:
    """Walk the document in order (iteratively: depth is bounded but may be raised) and
    raise at the first marker the parser left."""
    stack: list[tuple[str, Any]] = [("", doc)]
    while stack:
        path, value = stack.pop()
        why = _oddity(value, surrogates)
        if why is not None:
            where = path or "(top level)"
            if isinstance(value, LongNumber):
                raise LimitError(
                    file, where, f"a number literal of {len(value.text)} characters "
                    f"({value!r}) is longer than the {raise_hint('max_number_chars', lim)}",
                )
            raise RecordingError(file, where, why)
        if isinstance(value, dict):
            items: list[tuple[str, Any]] = []
            for k, v in value.items():
                child = json_key(path, k)
                if surrogates and _SURROGATE.search(k):
                    items.append((child, _BadKey(k)))
                else:
                    items.append((child, v))
            stack.extend(reversed(items))
        elif isinstance(value, list):
            stack.extend((f"{path}[{k}]", v) for k, v in reversed(list(enumerate(value))))
        elif isinstance(value, _BadKey):
            raise RecordingError(file, path, "object key: " + _surrogate_message(value.key))


class _BadKey:
    __slots__ = ("key",)

    def __init__(self, key: str) -> None:
        self.key = key


# --------------------------------------------------------------------------- numbers


def check_magnitude(values: npt.NDArray[np.float64], file: str,
                    place: Callable[[tuple[int, ...]], str], limits: Limits | None = None,
                    what: str = "coordinate", unit: str = "m") -> None:
    """Refuse the first finite value with ``|v| > max_coordinate`` (``place`` turns its
    index into a path): beyond it a coordinate is a unit mistake or garbage, and squared
    distances would overflow. NaN is left to the caller (visibility rules differ)."""
    lim = limits if limits is not None else current_limits()
    with np.errstate(invalid="ignore"):
        big = np.abs(values) > lim.max_coordinate
    if np.any(big):
        idx = tuple(int(i) for i in np.argwhere(big)[0])
        v = float(values[idx])
        raise LimitError(
            file, place(idx),
            f"{what} {v:.12g} {unit} is beyond the {raise_hint('max_coordinate', lim)}",
        )


def frame_gaps(numbers: Sequence[int], max_listed: int = 10) -> str:
    """``"5-7, 12"`` for the numbers missing between the first and the last of the sorted
    ``numbers``, found between neighbours (never by expanding the range: frames 0-4 and
    10**9 are one gap, not a billion numbers); past ``max_listed`` gaps, "and N more"."""
    arr = np.asarray(numbers, dtype=np.int64)
    jumps = np.flatnonzero(np.diff(arr) > 1)
    parts: list[str] = []
    for i in jumps[:max_listed].tolist():
        lo, hi = int(arr[i]) + 1, int(arr[i + 1]) - 1
        parts.append(str(lo) if lo == hi else f"{lo}-{hi}")
    if jumps.size > max_listed:
        parts.append(f"and {jumps.size - max_listed} more")
    return ", ".join(parts)
