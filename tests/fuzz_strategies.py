"""Hypothesis strategies shared by the fuzz tests: hostile numbers and names, and
byte-level mutations of valid files (what an attacker or a broken writer produces)."""

from __future__ import annotations

import os
import re
from typing import Any

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

#: ``make test`` runs a brief pass, ``make fuzz`` (ESEC_FUZZ_EXAMPLES=...) a long one; the
#: runs are derandomised (same cases every run) unless ESEC_FUZZ_SEED asks otherwise.
EXAMPLES = int(os.environ.get("ESEC_FUZZ_EXAMPLES", "12"))
FUZZ = settings(
    max_examples=EXAMPLES, deadline=None, derandomize="ESEC_FUZZ_SEED" not in os.environ,
    database=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.filter_too_much],
)

#: Numbers a broken or hostile writer produces: edges of float, huge ints, tiny values.
EXTREMES: list[Any] = [
    0, -0.0, 1, -1, 0.5, 1e-320, 5e-324, 1e-170, 999_999.0, 1e6, 1_000_001, -1e6 - 1,
    1.7976931348623157e308, -1.7976931348623157e308, 2e19, 1e200, 2**63, 2**64 - 1, -(2**63),
    10**30, float("nan"), float("inf"), float("-inf"),
]
numbers = st.one_of(
    st.sampled_from(EXTREMES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**25), max_value=10**25),
)
#: Mostly plausible coordinates (so that extraction runs), sometimes anything.
coordinates = st.one_of(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0),
                        numbers, st.sampled_from([None, True, "0.1", [], {}]))
odd_text = st.one_of(
    st.text(max_size=8),
    st.sampled_from(["\ud800", "a\udfff", "\n", "c 9", "x" * 5000, "\u202e", "\x00",
                     "\U0001f600", "right hand_1", "LeftHand", "hand", "table"]),
)

_NUMBER = re.compile(rb"-?[0-9]+(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?")
_HOSTILE: list[bytes] = [
    b"9" * 400, b"9" * 5000, b"-" + b"1" * 4301, b"1e400", b"-1e400", b"NaN", b"Infinity",
    b"1.7976931348623157e308", b"2e19", b"1e-400", b"0", b"-0", b"true", b"null", b'"1"',
    b"1e6", b"1000001", b"18446744073709551616", b"[]", b"{}",
]


@st.composite
def mutations(draw: st.DrawFn, base: bytes, max_ops: int = 4) -> bytes:
    """``base`` after 1 to ``max_ops`` edits: bit flips, inserted, deleted or repeated
    bytes, truncation, a number literal replaced by a hostile one, deep brackets, long
    digit runs, a byte-order mark, a non-ASCII or control byte."""
    data = bytearray(base)
    for _ in range(draw(st.integers(1, max_ops))):
        op = draw(st.sampled_from(["flip", "insert", "delete", "repeat", "truncate", "number",
                                   "number", "number", "deep", "digits", "bom", "byte"]))
        pos = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[pos] ^= 1 << draw(st.integers(0, 7))
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete":
            del data[pos : pos + draw(st.integers(1, 16))]
        elif op == "repeat":
            n = draw(st.integers(1, 64))
            data[pos:pos] = data[pos : pos + n] * draw(st.integers(1, 50))
        elif op == "truncate":
            del data[pos:]
        elif op == "number":
            found = list(_NUMBER.finditer(bytes(data)))
            if found:
                m = found[draw(st.integers(0, len(found) - 1))]
                data[m.start() : m.end()] = draw(st.sampled_from(_HOSTILE))
        elif op == "deep":
            k = draw(st.sampled_from([50, 101, 999, 5000]))
            data[pos:pos] = b"[" * k + b"]" * k * draw(st.sampled_from([1, 1, 0]))
        elif op == "digits":
            data[pos:pos] = b"7" * draw(st.sampled_from([101, 4300, 4301, 20000]))
        elif op == "bom":
            data[0:0] = b"\xef\xbb\xbf"
        elif op == "byte":
            data[pos:pos] = draw(st.sampled_from([b"\xae", b"\xc2\xae", b"\x00", b"\r",
                                                  b"\xff", b"\\ud800", b"\n"]))
    return bytes(data)
