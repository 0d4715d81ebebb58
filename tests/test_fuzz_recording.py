"""Fuzzing the recording reader through the command line: generated documents over the
format's structure (hostile numbers, names, nesting) and byte-level mutations of valid
files, plain and gzip. Every case must end in exit 0, or exit 2 with one error line,
within the harness's time and memory bounds and without a numpy warning."""

from __future__ import annotations

import gzip
import json
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fuzz_harness import Sandbox
from fuzz_strategies import FUZZ, coordinates, mutations, numbers, odd_text

FIXTURE = Path(__file__).parent / "fixtures" / "put_on_top.json"
COMMANDS = [["validate"], ["extract"], ["extract", "--json"], ["extract", "--sec"]]


@pytest.fixture(scope="module")
def sandbox() -> Iterator[Sandbox]:
    box = Sandbox()
    yield box
    box.close()


def _odd(draw: st.DrawFn, chance: int = 8) -> bool:
    """One field in ``chance`` is odd: most documents stay valid, so extraction runs."""
    return draw(st.integers(0, chance - 1)) == chance - 1  # Hypothesis favours 0


def _value(draw: st.DrawFn, plausible: st.SearchStrategy[Any]) -> Any:
    return draw(numbers if _odd(draw, 12) else plausible)


def _box(draw: st.DrawFn) -> list[Any]:
    if _odd(draw, 10):
        return [draw(coordinates) for _ in range(draw(st.sampled_from([6, 6, 5, 7])))]
    lo = [draw(st.floats(-2.0, 2.0)) for _ in range(3)]
    hi = [a + draw(st.floats(0.0, 0.3)) for a in lo]
    return lo + hi


@st.composite
def documents(draw: st.DrawFn) -> dict[str, Any]:
    """Documents with the format's shape whose fields are sometimes odd."""
    n = draw(st.integers(1, 4))
    names = st.one_of(st.sampled_from(["hand", "table", "c1", "c2", "cup", "c 9", "o_1"]),
                      odd_text) if _odd(draw, 3) else st.sampled_from(["hand", "table", "c1",
                                                                       "c2", "cup"])
    ids = draw(st.lists(names, min_size=n, max_size=n, unique=True))
    objects: list[dict[str, Any]] = []
    for k, i in enumerate(ids):
        obj: dict[str, Any] = {"id": i}
        if draw(st.booleans()):
            obj["role"] = draw(st.sampled_from(["hand", "ground", "Hand", None, 3])
                               if _odd(draw) else st.sampled_from(["hand", None]))
        if _odd(draw, 4) and k > 0:
            obj["parent"] = draw(st.sampled_from([*ids, "zz", None]) if _odd(draw)
                                 else st.sampled_from(ids[:k]))
        objects.append(obj)
    frames = []
    t = 0.0
    for _ in range(draw(st.integers(1, 12))):
        t = _value(draw, st.just(t + 1 / 30))
        geo: dict[str, Any] = {}
        for i in draw(st.lists(st.sampled_from(ids), max_size=n, unique=True)):
            if _odd(draw, 5):
                quat = draw(st.lists(st.sampled_from([0.0, 1.0, -1.0, 1e200, 1e-170, 5e-324,
                                                      1e308, 0.5]), min_size=4, max_size=4))
                geo[i] = {"cube": {"center": [_value(draw, st.floats(-2, 2)) for _ in "xyz"],
                                   "size": [_value(draw, st.floats(0.01, 0.5)) for _ in "xyz"],
                                   "quat": quat}}
            else:
                geo[i] = {"box": _box(draw)}
        frames.append({"t": t, "objects": geo})
    doc: dict[str, Any] = {
        "format": "esec.recording/2" if _odd(draw, 20) else "esec.recording/1",
        "fps": _value(draw, st.sampled_from([30.0, 10, 120.0, 1e6, 0.5])),
        "units": "mm" if _odd(draw, 20) else "m",
        "up": draw(st.sampled_from(["+z", "-y", "+y", "z"] if _odd(draw, 20) else ["+z", "-y"])),
        "objects": objects, "frames": frames,
    }
    if _odd(draw, 3):
        doc["extra"] = draw(st.recursive(st.one_of(numbers, odd_text, st.none()),
                                         lambda kids: st.lists(kids, max_size=3)
                                         | st.dictionaries(odd_text, kids, max_size=3),
                                         max_leaves=12))
    return doc


def _judge(result: dict[str, Any]) -> None:
    assert result["outcome"] == "ok", json.dumps(result, indent=1)[:3000]


@FUZZ
@given(doc=documents(), command=st.sampled_from(COMMANDS), packed=st.booleans())
def test_generated_documents(sandbox: Sandbox, doc: dict[str, Any], command: list[str],
                             packed: bool) -> None:
    text = json.dumps(doc, allow_nan=True).encode("utf-8", "surrogatepass")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / ("r.json.gz" if packed else "r.json")
        path.write_bytes(gzip.compress(text) if packed else text)
        _judge(sandbox.run([*command, str(path)]))


@FUZZ
@given(data=st.data(), command=st.sampled_from(COMMANDS),
       layer=st.sampled_from(["json", "json", "gzip-text", "gzip-bytes"]))
def test_mutated_valid_files(sandbox: Sandbox, data: st.DataObject, command: list[str],
                             layer: str) -> None:
    base = FIXTURE.read_bytes()
    with tempfile.TemporaryDirectory() as tmp:
        if layer == "json":
            path, raw = Path(tmp) / "r.json", data.draw(mutations(base, 2))
        elif layer == "gzip-text":
            path, raw = Path(tmp) / "r.json.gz", gzip.compress(data.draw(mutations(base, 2)))
        else:
            path, raw = Path(tmp) / "r.json.gz", data.draw(mutations(gzip.compress(base)))
        path.write_bytes(raw)
        _judge(sandbox.run([*command, str(path)]))
