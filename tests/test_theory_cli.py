"""CLI of the analyses: `esec tree`, `cluster`, `grammar`, `theory` (JSON shapes, errors)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import re
from pathlib import Path

import pytest

from esec.chain import Chain, sec_from_chain
from esec.cli import main
from esec.library import action_to_text, load_library
from esec.symbols import Symbol


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def twin_library(tmp_path: Path) -> Path:
    """A folder with two real library actions and an exact copy of the second."""
    lib = list(load_library().values())
    first, second = lib[0], lib[1]
    copy = dataclasses.replace(
        second, name=f"{second.name}_copy", number=99,
        chain=Chain(second.chain.matrix, name=f"{second.name}_copy"),
    )
    folder = tmp_path / "lib"
    folder.mkdir()
    for act in (first, second, copy):
        (folder / f"{act.number:02d}_{act.name}.esec").write_text(action_to_text(act))
    return folder


def test_tree_json_shape(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "tree", "--json")
    assert code == 0
    doc = json.loads(out)
    assert set(doc) == {"actions", "distinguishable", "mean_prediction_power"}
    assert list(doc["actions"]) == list(load_library())
    for entry in doc["actions"].values():
        assert set(entry) == {"column", "columns", "prediction_power", "distinguishable"}
        assert 1 <= entry["column"] <= entry["columns"]
        expected = 1 - entry["column"] / entry["columns"]  # JSON: fractions, not percent
        assert entry["prediction_power"] == pytest.approx(
            expected if entry["distinguishable"] else 0.0)
    assert doc["distinguishable"] == sum(e["distinguishable"] for e in doc["actions"].values())
    sec = json.loads(run(capsys, "tree", "--sec", "--json")[1])
    assert sec["distinguishable"] <= doc["distinguishable"]


def test_tree_on_a_user_library(capsys: pytest.CaptureFixture[str], twin_library: Path) -> None:
    code, out, _ = run(capsys, "tree", "--json", "--library", str(twin_library))
    assert code == 0
    doc = json.loads(out)
    names = list(doc["actions"])
    assert len(names) == 3
    # The copy and its original can never be told apart; the other action can.
    assert [doc["actions"][n]["distinguishable"] for n in names] == [True, False, False]
    assert doc["distinguishable"] == 1
    code, out, _ = run(capsys, "tree", "--library", str(twin_library))
    assert "never told apart" in out


def test_cluster_json_and_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                               twin_library: Path) -> None:
    png = tmp_path / "d.png"
    code, out, _ = run(capsys, "cluster", "--json", "--plot", str(png),
                       "--library", str(twin_library))
    assert code == 0
    doc = json.loads(out)
    assert set(doc) >= {"framework", "cut", "clusters", "labels", "zero_distance_pairs"}
    assert doc["cut"] == 0.5
    names = list(doc["labels"])
    assert doc["zero_distance_pairs"] == [[names[1], names[2]]]
    assert doc["labels"][names[1]] == doc["labels"][names[2]]
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_grammar_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "grammar", "--json")
    assert code == 0
    doc = json.loads(out)
    assert {"start", "rules", "counts", "probabilities", "thesis_table3"} <= set(doc)
    for source, probs in doc["probabilities"].items():
        assert sum(probs.values()) == pytest.approx(1.0), source
    assert doc["thesis_table3"]["Ar"]["Ar"] == 0.7934
    code, out, _ = run(capsys, "grammar", "--thesis-alphabet")
    assert code == 0
    assert "Ar -> Ar" in out and "0.7934" in out
    assert " To -> " not in out


def _prediction_events(chains: dict[str, Chain]) -> dict[str, tuple[int, int, bool]]:
    """Thesis §4.10 written out directly: an action's prediction event E is the fewest
    leading columns no other chain shares; (E, N, told apart), E = N when never."""
    cols = {name: [tuple(c.matrix[:, k]) for k in range(c.n_columns)]
            for name, c in chains.items()}
    out = {}
    for name, mine in cols.items():
        n = len(mine)
        e = next((k for k in range(1, n + 1)
                  if not any(other[:k] == mine[:k] for o, other in cols.items()
                             if o != name)), None)
        out[name] = (n, n, False) if e is None else (e, n, True)
    return out


def _merged_transitions(chains: list[Chain]) -> dict[tuple[str, str], int]:
    """Appendix A's counting written out directly: consecutive cells of every row of every
    chain, with To, Bo and ArT read as Ab, Be and Ar."""
    merge = {"To": "Ab", "Bo": "Be", "ArT": "Ar"}
    counts: dict[tuple[str, str], int] = {}
    for chain in chains:
        for row in chain.matrix:
            names = [merge.get(Symbol(int(v)).name, Symbol(int(v)).name) for v in row]
            for a, b in itertools.pairwise(names):
                counts[(a, b)] = counts.get((a, b), 0) + 1
    return counts


def _table(text: str) -> dict[str, list[str]]:
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("| ---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows.setdefault(cells[0], cells[1:])
    return rows


def test_theory_reports_esecs_own_figures(capsys: pytest.CaptureFixture[str],
                                          tmp_path: Path) -> None:
    target = tmp_path / "theory.md"
    code, out, _ = run(capsys, "theory", "--out", str(target))
    assert code == 0 and str(target) in out
    text = target.read_text()
    rows = _table(text)
    library = load_library()
    esec_ev = _prediction_events({n: a.chain for n, a in library.items()})
    sec_ev = _prediction_events({n: sec_from_chain(a.chain) for n, a in library.items()})
    n = len(library)

    def mean_pe(ev: dict[str, tuple[int, int, bool]]) -> float:
        return sum((1 - e / c) * 100 if ok else 0.0 for e, c, ok in ev.values()) / len(ev)

    def per_column(ev: dict[str, tuple[int, int, bool]]) -> str:
        counts: dict[int, int] = {}
        for e, _, ok in ev.values():
            if ok:
                counts[e] = counts.get(e, 0) + 1
        return ", ".join(f"{k} at {c}" for c, k in sorted(counts.items()))

    told = sum(ok for _, _, ok in esec_ev.values())
    sec_told = sum(ok for _, _, ok in sec_ev.values())
    assert rows["ESEC: actions told apart"][1] == f"{told}/{n}"
    assert rows["SEC: actions told apart"][1] == f"{sec_told}/{n}"
    assert rows["ESEC: mean P_E"][1] == f"{mean_pe(esec_ev):.2f} %"
    assert rows["SEC: mean P_E"][1] == f"{mean_pe(sec_ev):.2f} %"
    assert rows["ESEC: actions unique at column"][1] == per_column(esec_ev)
    assert rows["SEC: actions unique at column"][1] == per_column(sec_ev)
    assert rows["ESEC: columns needed to tell all apart"][1] == str(
        max(e for e, _, ok in esec_ev.values() if ok))
    # The per-action rows: E/N and P_E of each action.
    for name, (e, c, ok) in esec_ev.items():
        row = next(r for r in rows.values() if len(r) >= 6 and r[0] == name)
        assert row[2] == f"{e}/{c}" and row[3] == f"{(1 - e / c) * 100 if ok else 0.0:.2f}"
        se, sc, sok = sec_ev[name]
        assert row[4] == f"{se}/{sc}" + ("" if sok else " (never)")
    # Grammar: Ar -> Ar as counted from the chains themselves.
    counts = _merged_transitions([a.chain for a in library.values()])
    from_ar = sum(v for (a, _), v in counts.items() if a == "Ar")
    ar_row = rows["Ar → Ar"]
    assert ar_row[0] == "0.7934"  # the thesis' Table 3 beside ours
    assert ar_row[2] == str(counts[("Ar", "Ar")])
    assert ar_row[1] == f"{counts[('Ar', 'Ar')] / from_ar:.4f}"
    assert f"esec counts {from_ar} over {n} chains" in text
    # The page and the figure it shows, nothing else (a page linking a missing image was
    # what `esec theory --out elsewhere/theory.md` used to leave).
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dendrogram.png", "theory.md"]
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert images and all((tmp_path / i).is_file() for i in images)
    assert (tmp_path / "dendrogram.png").read_bytes().startswith(b"\x89PNG")
    code, out, _ = run(capsys, "theory", "--out", "-")
    assert out == text


@pytest.mark.parametrize("argv", [
    ["tree", "--library-dir", "/no/such/folder"],
    ["cluster", "--cut", "0"],
    ["grammar", "--library-dir", "/no/such/folder"],
    ["theory", "--library-dir", "/no/such/folder", "--out", "-"],
])
def test_errors_are_one_line_exit_2(capsys: pytest.CaptureFixture[str],
                                    argv: list[str]) -> None:
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err.startswith("esec: error:") and err.count("\n") == 1


@pytest.mark.parametrize("command", ["tree", "grammar", "cluster"])
def test_old_library_folder_spelling_warns_then_works(
        capsys: pytest.CaptureFixture[str], command: str) -> None:
    code, out, err = run(capsys, command, "--library", "/no/such/folder")
    assert code == 2 and out == ""
    assert err.splitlines()[0] == (
        "esec: warning: --library DIR is deprecated; use --library-dir DIR")
    assert err.splitlines()[1].startswith("esec: error:") and "/no/such/folder" in err
    assert err.count("\n") == 2


def test_bad_library_file_names_the_file(capsys: pytest.CaptureFixture[str],
                                         tmp_path: Path) -> None:
    (tmp_path / "01_bad.esec").write_text("format: esec.library/1\nname: bad\n")
    code, _, err = run(capsys, "tree", "--library", str(tmp_path))
    assert code == 2
    assert "01_bad.esec" in err


def test_online_cluster_json(capsys: pytest.CaptureFixture[str], twin_library: Path) -> None:
    code, out, _ = run(capsys, "cluster", "--online", "--threshold", "99.5", "--json",
                       "--library", str(twin_library))
    assert code == 0
    doc = json.loads(out)
    names = [n for cluster in doc["clusters"] for n in cluster]
    assert len(names) == 3 and doc["threshold"] == pytest.approx(0.995)  # JSON: a fraction
    # Only the exact copy is above 99.5 % similar to its original.
    assert sorted(len(c) for c in doc["clusters"]) == [1, 2]
