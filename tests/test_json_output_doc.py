"""docs/json-output.md against what classify, predict and evaluate print with --json: every
key printed is documented, every documented key is printed, and every key documented as a
fraction holds numbers in [0, 1] (the unit the page promises)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from esec.cli import main
from esec.sim import simulate_dataset

DOC = Path(__file__).resolve().parents[1] / "docs" / "json-output.md"


def _tables(command: str) -> list[dict[str, str]]:
    """The tables of the page's section on ``esec COMMAND``: per table, key -> unit."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split(f"## `esec {command} ", 1)[1].split("\n## ", 1)[0]
    tables: list[dict[str, str]] = []
    for block in re.split(r"\n\s*\n", section):
        rows = [line for line in block.splitlines() if line.startswith("| `")]
        if not rows:
            continue
        table: dict[str, str] = {}
        for row in rows:
            cells = [c.strip() for c in row.strip("|").split("|")]
            for key in re.findall(r"`([^`]+)`", cells[0]):
                table[key] = cells[2]
        tables.append(table)
    return tables


def _numbers(value: Any) -> list[float]:
    if isinstance(value, bool) or value is None:
        return []
    if isinstance(value, int | float):
        return [float(value)]
    if isinstance(value, dict):
        return [x for v in value.values() for x in _numbers(v)]
    if isinstance(value, list):
        return [x for v in value for x in _numbers(v)]
    return []


#: Keys documented as given only for takes read with ``--from`` (tests/test_episodes_cli.py
#: checks them there); these tests read recording files.
ONLY_WITH_FROM = {"hand"}


def _check(rows: list[dict[str, Any]], table: dict[str, str]) -> None:
    printed = {k for row in rows for k in row}
    assert printed == set(table) - ONLY_WITH_FROM, (printed ^ set(table))
    for key, unit in table.items():
        if unit == "fraction" and key not in ONLY_WITH_FROM:
            values = [x for row in rows for x in _numbers(row[key])]
            assert values, key
            assert all(0.0 <= x <= 1.0 for x in values), (key, values)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("ds")
    simulate_dataset(root, 3, seed=3, noise="none", actions=("push", "put_on_top", "take_down"),
                     show_progress=False)
    return root


def _json(args: list[str], capsys: pytest.CaptureFixture[str]) -> Any:
    assert main(args) == 0
    return json.loads(capsys.readouterr().out)


def test_classify_json_is_as_documented(dataset: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    query = sorted((dataset / "push").iterdir())[0]
    (table,) = _tables("classify")
    _check(_json(["classify", str(query), "--train", str(dataset), "--workers", "1",
                  "--json"], capsys), table)


def test_predict_json_is_as_documented(dataset: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    queries = [sorted((dataset / a).iterdir())[0] for a in ("push", "take_down")]
    top, trajectory = _tables("predict")
    docs = _json(["predict", *map(str, queries), "--train", str(dataset), "--workers", "1",
                  "--json"], capsys)
    _check(docs, top)
    _check([b for d in docs for b in d["trajectory"]], trajectory)
    def guesses(b: dict[str, Any]) -> bool:  # the entry names the label, untied
        top = max(b["scores"].values())
        return bool(b["label"] == d["label"]
                    and sum(v == top for v in b["scores"].values()) == 1)

    for d in docs:  # stable_from_frame: the first frame of the final run of the label
        t, pending = [], list(d["openings"])  # in stream order
        for b in d["trajectory"]:
            while pending and pending[0]["column"] <= b["column"]:
                t.append(pending.pop(0))
            t.append(b)
        t += pending
        if not guesses(t[-1]):
            assert d["stable_from_frame"] == d["last_frame"]
            continue
        k = len(t)
        while k > 0 and guesses(t[k - 1]):
            k -= 1
        assert d["stable_from_frame"] == t[k]["frame"]
    # Under the thesis' rule the calibrated fields are null, as documented.
    thesis = _json(["predict", str(queries[0]), "--train", str(dataset), "--workers", "1",
                    "--rule", "thesis", "--json"], capsys)
    assert thesis["belief_threshold"] is None and thesis["target_precision"] is None
    assert all(b["probabilities"] is None for b in thesis["trajectory"])


def test_evaluate_json_is_as_documented(dataset: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    (table,) = _tables("evaluate")
    doc = _json(["evaluate", str(dataset), "--cv", "2", "--workers", "1", "--json"], capsys)
    assert set(doc) == {*table, "methods", "setup"}
    for method in doc["methods"].values():
        _check([method], table)
    for r in doc["recordings"]:
        assert 0.0 <= r["prediction_power"] <= 1.0
