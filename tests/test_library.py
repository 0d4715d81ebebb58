"""The theoretical library: package data, transcriptions pinned to the thesis, the parser."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import esec.cli
from esec.chain import ROW_LABELS, sec_from_chain
from esec.errors import ChainError, EsecError
from esec.library import (
    SUBGROUPS,
    Group,
    Subgroup,
    action,
    action_from_text,
    action_to_text,
    library_chains,
    load_library,
    read_action,
    read_library,
)
from esec.symbols import spell

CH5 = ("chop", "cut", "hide", "uncover", "put_on_top", "take_down", "lay", "push", "shake", "stir")


def cell(name: str, row: str, column: int) -> str:
    """The symbol at thesis row label ``row`` (e.g. "ssr:1,2") and 1-based ``column``."""
    chain = action(name).chain
    return spell(int(chain.matrix[ROW_LABELS.index(row), column - 1]))


def row(name: str, label: str) -> str:
    chain = action(name).chain
    return " ".join(spell(int(v)) for v in chain.matrix[ROW_LABELS.index(label)])


# ----------------------------------------------------------------------------- the library


def test_library_has_the_35_actions_of_fig_9_in_number_order() -> None:
    lib = load_library()
    assert len(lib) == 35
    assert [a.number for a in lib.values()] == list(range(1, 36))
    for name, act in lib.items():
        assert act.name == name == act.chain.name
        assert act.chain.matrix.shape[0] == 30
        assert len(act.events) == act.chain.n_columns
        assert SUBGROUPS[Group(act.group)] >= {Subgroup(act.subgroup)}
        assert act.source.startswith(("thesis Fig. 5.", "authored: "))
    assert set(CH5) <= set(lib)
    assert sum(a.source.startswith("thesis") for a in lib.values()) == 10


def test_fig_9_numbers_and_names() -> None:
    # Fig. 9 caption: (4) Lay; (5) Push/Pull; (6) Stir; (11) Shake; (18) Cut; (19) Chop;
    # (24) Take down; (28) Uncover by pick & place; (30) Put on top; (34) Put over.
    numbers = {
        "lay": 4,
        "push": 5,
        "stir": 6,
        "shake": 11,
        "cut": 18,
        "chop": 19,
        "take_down": 24,
        "uncover": 28,
        "put_on_top": 30,
        "hide": 34,
    }
    for name, number in numbers.items():
        assert action(name).number == number
    assert action("hide").title.startswith("Put over")
    assert action("uncover").title == "Uncover by pick & place"


def test_groups_follow_section_4_1() -> None:
    assert action("push").subgroup == "rearrange"
    assert action("cut").subgroup == "destroy"
    assert action("take_down").subgroup == "take-down"
    assert action("break").group == "separation"
    assert action("hide").subgroup == "hide"
    assert action("put_on_top").subgroup == "construct"
    # every subgroup is used by at least one action
    assert {a.subgroup for a in load_library().values()} == {s.value for s in Subgroup}


def test_files_are_named_by_number_and_name() -> None:
    folder = Path(__file__).parents[1] / "src" / "esec" / "data" / "library"
    names = sorted(p.name for p in folder.glob("*.esec"))
    assert names == sorted(f"{a.number:02d}_{a.name}.esec" for a in load_library().values())
    assert list(read_library(folder)) == list(load_library())


def test_load_is_cached_and_callers_cannot_corrupt_it() -> None:
    first = load_library()
    first.pop("cut")
    assert "cut" in load_library()
    assert load_library()["chop"] is action("chop")
    with pytest.raises(ValueError):
        action("chop").chain.matrix[0, 0] = 3


def test_unknown_action_lists_the_names() -> None:
    with pytest.raises(EsecError, match=r"unknown library action 'slice'.*hit, poke"):
        action("slice")


def test_library_chains() -> None:
    assert [c.name for c in library_chains()] == list(load_library())
    assert [c.name for c in library_chains(["cut", "chop"])] == ["cut", "chop"]
    with pytest.raises(ChainError):
        library_chains(["cut", "nope"])


def test_every_action_is_distinguishable_by_its_esec_prefixes() -> None:
    # §5.4.1: the ESEC prediction tree tells all 35 apart — no chain is a prefix of another.
    chains = library_chains()
    for i, a in enumerate(chains):
        for b in chains[i + 1 :]:
            k = min(a.n_columns, b.n_columns)
            assert not np.array_equal(a.matrix[:, :k], b.matrix[:, :k]), (a.name, b.name)


def test_all_start_with_the_hand_far_away_and_entering() -> None:
    for chain in library_chains():
        hg = ROW_LABELS.index("tn:H,G")
        assert chain.column(0)[hg] == "N" and chain.column(0)[hg + 10] == "O"
        assert chain.column(1)[hg + 10] == "Ab" and chain.column(1)[hg + 20] == "S"


def test_all_end_with_the_hand_gone_and_objects_left_as_they_were() -> None:
    # Table 1: the hand touches nothing at the end; leaving changes no object-object pair.
    hand_rows = [i for i, lab in enumerate(ROW_LABELS) if lab.split(":")[1].startswith("H")]
    object_rows = [i for i in range(30) if i not in hand_rows]
    for chain in library_chains():
        last = chain.column(chain.n_columns - 1)
        for i in hand_rows:
            assert last[i] in {"N", "O", "Q", "A", "U", "X"}, (chain.name, ROW_LABELS[i])
        before = chain.matrix[object_rows, -2]
        assert np.array_equal(chain.matrix[object_rows, -1], before), chain.name


def test_the_longest_chains_have_14_columns_like_pouring_in_section_5_4_1() -> None:
    # §5.4.1: "the most complex action ('pouring') has in total 14 columns"
    lengths = {a.name: a.chain.n_columns for a in load_library().values()}
    assert max(lengths.values()) == 14
    assert max(n for name, n in lengths.items() if name.startswith("pour")) == 14


# ----------------------------------------------------------------------------- pins


def test_chapter_5_column_counts() -> None:
    # the column numbers printed under Figures 5.19-5.28
    expected = {
        "chop": 14,
        "cut": 13,
        "hide": 8,
        "uncover": 10,
        "put_on_top": 8,
        "take_down": 8,
        "lay": 7,
        "push": 6,
        "shake": 9,
        "stir": 14,
    }
    assert {n: action(n).chain.n_columns for n in CH5} == expected


def test_chop_fig_5_19() -> None:
    assert row("chop", "tn:1,G") == "U U T N N N T N N N N T T T"
    assert cell("chop", "ssr:1,2", 6) == "In"  # printed "in"
    assert cell("chop", "ssr:H,1", 14) == "O"  # printed "0"
    assert cell("chop", "ssr:2,3", 10) == "X"  # printed Greek "Χ"
    # merged cells: printed "U U ArT Ar 0" and "U U HT MT HT MT MA Q"
    assert row("chop", "ssr:H,1") == "U U " + "ArT " * 10 + "Ar O"
    assert row("chop", "dsr:H,1") == "U U HT MT HT " + "MT " * 7 + "MA Q"
    assert cell("chop", "dsr:1,3", 9) == "FMT"


def test_cut_fig_5_20() -> None:
    assert cell("cut", "ssr:1,3", 6) == "U"  # printed "J"
    assert cell("cut", "ssr:1,2", 6) == "In"  # printed "in"
    # printed "U U То Ab То To To" (Cyrillic То, merged Ab run)
    assert row("cut", "ssr:1,G") == "U U To " + "Ab " * 7 + "To To To"
    assert row("cut", "dsr:H,1") == "U U HT " + "MT " * 8 + "MA Q"
    assert row("cut", "dsr:1,G") == "U U HT MA S GC MA MA MA GC HT HT HT"
    assert cell("cut", "tn:1,3", 8) == "T"


def test_hide_fig_5_21() -> None:
    assert cell("hide", "tn:H,2", 6) == "A"  # printed "Α" (Greek)
    assert cell("hide", "ssr:1,2", 7) == "A"  # printed "А" (Cyrillic)
    assert cell("hide", "ssr:H,1", 8) == "O"  # printed "0"
    assert row("hide", "dsr:H,G") == "Q S S MA GC S S Q"
    assert cell("hide", "tn:H,1", 3) == "T"  # printed Cyrillic "T" in row "Н, 1"


def test_uncover_fig_5_22() -> None:
    assert cell("uncover", "ssr:1,2", 4) == "Sa"  # printed "sa"
    assert cell("uncover", "ssr:1,2", 3) == "U"  # printed "0" where touch 1,2 is U
    assert cell("uncover", "ssr:1,3", 3) == "U"  # printed "0"
    assert cell("uncover", "ssr:1,3", 8) == "U"  # printed "J"
    assert cell("uncover", "dsr:2,G", 2) == "U"  # printed "Ū"
    assert row("uncover", "tn:H,2") == "U U U N N N N N N N"  # label line garbled
    assert row("uncover", "dsr:1,2") == "U U U FMT FMT MA MA S S S"


def test_put_on_top_fig_5_23() -> None:
    assert cell("put_on_top", "ssr:H,1", 2) == "U"  # printed "O"
    assert cell("put_on_top", "ssr:H,2", 4) == "U"  # printed "5"
    assert cell("put_on_top", "ssr:3,G", 4) == "U"  # printed "_"
    assert cell("put_on_top", "dsr:H,3", 4) == "U"  # printed Arabic "٥"
    assert cell("put_on_top", "tn:2,G", 4) == "U"  # printed "0"
    assert cell("put_on_top", "dsr:H,1", 2) == "U"  # printed "5"
    assert row("put_on_top", "tn:H,1") == "U U T T T N N A"
    assert row("put_on_top", "ssr:H,G") == "O Ab Ab Ab Ab Ab O A"


def test_take_down_fig_5_24() -> None:
    assert cell("take_down", "dsr:H,1", 8) == "Q"  # printed "ď"
    assert row("take_down", "dsr:H,2") == "U U S MA MA S MA Q"
    assert row("take_down", "ssr:1,2") == "U U To Ab Ab Ar Ar Ar"
    assert row("take_down", "tn:1,G") == "U U N N N T T T"


def test_lay_fig_5_25() -> None:
    assert row("lay", "ssr:H,1") == "U U ArT To To Ab O"
    assert cell("lay", "ssr:H,3", 5) == "U"  # printed "J"
    assert cell("lay", "ssr:3,G", 6) == "U"  # printed "_"
    assert cell("lay", "dsr:1,3", 4) == "U"  # printed "0"
    assert row("lay", "dsr:1,G") == "U U HT FMT HT HT HT"


def test_push_fig_5_26() -> None:
    assert row("push", "tn:1,G") == "U U T T T T"  # printed "U U T T T | U T": two glyphs in cell 6
    assert cell("push", "dsr:H,3", 2) == "U"  # printed "J"
    assert row("push", "dsr:H,1") == "U U HT MT MA Q"
    assert row("push", "ssr:H,G") == "O Ab Ab Ab Ab O"


def test_shake_fig_5_27() -> None:
    assert cell("shake", "tn:H,3", 5) == "U"  # printed "Ü"
    assert cell("shake", "dsr:1,2", 6) == "U"  # printed "5"
    assert cell("shake", "dsr:1,2", 4) == "U"  # printed "0"
    assert row("shake", "dsr:H,G") == "Q S S MA S GC S S Q"
    assert row("shake", "ssr:1,G") == "U U To Ab Ab Ab To To To"


def test_stir_fig_5_28() -> None:
    assert cell("stir", "ssr:1,2", 7) == "In"  # printed "in"
    assert cell("stir", "tn:1,3", 1) == "U"  # printed "Ū"
    assert row("stir", "dsr:H,1") == "U U HT MT HT MT MT MT HT MT MT HT MA Q"
    # merged cells: printed "U U To Ab To To To" and "U U U U HT HT HT"
    assert row("stir", "ssr:1,G") == "U U To " + "Ab " * 8 + "To To To"
    assert row("stir", "dsr:2,G") == "U U U U" + " HT" * 10


def test_cut_and_chop_secs_differ_because_chop_touches_the_ground() -> None:
    # Fig. 5.19 column 7: "When the object 1 touches the ground" — so the chapter-5 SECs of
    # cut and chop are not identical (as §5.3 says of the older tables); see library-notes.
    cut, chop = (sec_from_chain(action(n).chain) for n in ("cut", "chop"))
    assert not chop.equals(cut)
    assert chop.n_columns == cut.n_columns + 2


def test_scratch_is_cut_outside_its_strokes() -> None:
    # Authored as "cut (Fig. 5.20) but the tool stays on the surface": outside the strokes
    # (the tool on the target's surface and the split) it keeps the printed cut's cells, so
    # that a cut is told from a scratch by the blade inside the target (In) and not by how
    # the library wrote the put-down (docs/library-notes.md, "Authored variants").
    cut, scratch = action("cut").chain.matrix, action("scratch").chain.matrix
    assert np.array_equal(scratch[:, :4], cut[:, :4])
    assert np.array_equal(scratch[:, 7:], cut[:, 8:])
    assert "In" not in row("scratch", "ssr:1,2").split()
    assert cell("cut", "ssr:1,2", 6) == "In"


# ----------------------------------------------------------------------------- the format


def _text(name: str = "push") -> str:
    return action_to_text(action(name))


@pytest.mark.parametrize("name", list(load_library()))
def test_text_round_trip(name: str) -> None:
    act = action(name)
    back = action_from_text(action_to_text(act), "x.esec")
    assert back.chain.equals(act.chain)
    fields = ("name", "number", "title", "group", "subgroup", "events", "source")
    assert all(getattr(back, f) == getattr(act, f) for f in fields)


def _replace_line(text: str, startswith: str, new: str) -> tuple[str, int]:
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith(startswith):
            lines[i] = new
            return "\n".join(lines) + "\n", i + 1
    raise AssertionError(startswith)


@pytest.mark.parametrize(
    ("startswith", "new", "message"),
    [
        ("group:", "group: hand", r"group: expected one of hand-only"),
        ("subgroup:", "subgroup: hide", r"subgroup 'hide' is not part of group 'hand-only'"),
        ("columns:", "columns: six", r"columns: expected a positive integer"),
        ("name:", "name: Push", r"name: expected a lower-case identifier"),
        ("format:", "format: esec.library/2", r"format: expected"),
        ("H,2", "H,3  U U U U U U", r"row 2 must be labelled 'H,2'"),
        ("H,1", "H,1  U U T T N", r"expected 6 cells"),
        ("H,1", "H,1  U U T T N Z", r"'Z' is not a touch symbol"),
        ("H,1", "H,1  U U T T N Ab", r"'Ab' is not a touch symbol"),
        ("3  ", "4  The hand touches object 1.", r"expected the sentence of column 3"),
        ("static", "dynamic", r"section 'dynamic' out of place; expected 'static'"),
        ("title:", "colour: red", r"expected a header 'key: value'"),
    ],
)
def test_parse_errors_name_file_and_line(startswith: str, new: str, message: str) -> None:
    text, line = _replace_line(_text(), startswith, new)
    with pytest.raises(ChainError, match=message) as info:
        action_from_text(text, "my.esec")
    assert str(info.value).startswith(f"my.esec:{line}: ")


def test_parse_errors_without_a_line() -> None:
    text = _text()
    with pytest.raises(ChainError, match=r"^my.esec: missing header 'columns'"):
        action_from_text(text.replace("columns: 6\n", ""), "my.esec")
    with pytest.raises(ChainError, match=r"^my.esec:\d+: group given without subgroup"):
        action_from_text(text.replace("subgroup: rearrange\n", ""), "my.esec")
    with pytest.raises(ChainError, match=r"^my.esec: missing section 'events'"):
        action_from_text(text.split("events")[0], "my.esec")
    body = text.split("\nevents\n")[0] + "\nevents\n1 a\n2 b\n"
    with pytest.raises(ChainError, match=r"^my.esec:\d+: events: expected 6 sentences"):
        action_from_text(body, "my.esec")
    with pytest.raises(ChainError, match=r"header 'name' given twice"):
        action_from_text("name: a\n" + text, "my.esec")


def test_parser_rejects_an_inconsistent_chain_naming_the_file() -> None:
    # touch T with dynamic S breaks eq. 13
    dynamic = "H,1  U   U   HT  MT  MA  Q"
    assert dynamic in _text()
    text = _text().replace(dynamic, "H,1  U   U   S   MT  MA  Q")
    with pytest.raises(ChainError, match=r"^my.esec: touch-dynamic: .*column 3"):
        action_from_text(text, "my.esec")


def test_labels_may_be_spelled_as_in_the_figures() -> None:
    text = _text().replace("\nH,1  ", "\nH, 1  ")
    assert action_from_text(text, "x").chain.equals(action("push").chain)


def test_read_action_and_library_errors(tmp_path: Path) -> None:
    with pytest.raises(ChainError, match=r"cannot read library file"):
        read_action(tmp_path / "missing.esec")
    with pytest.raises(ChainError, match=r"no \*\.esec library files"):
        read_library(tmp_path)
    with pytest.raises(ChainError, match=r"not a folder"):
        read_library(tmp_path / "nope")
    (tmp_path / "a.esec").write_text(_text("push"))
    (tmp_path / "b.esec").write_text(_text("push").replace("number: 5", "number: 6"))
    with pytest.raises(ChainError, match=r"action name 'push' defined twice"):
        read_library(tmp_path)
    (tmp_path / "b.esec").write_text(_text("lay").replace("number: 4", "number: 5"))
    with pytest.raises(ChainError, match=r"number 5 used by both"):
        read_library(tmp_path)
    (tmp_path / "b.esec").write_text(_text("lay"))
    assert list(read_library(tmp_path)) == ["lay", "push"]
    bad = tmp_path / "c.esec"
    bad.write_bytes(b"\xff\xfe")
    with pytest.raises(ChainError, match=r"c.esec: cannot read"):
        read_library(tmp_path)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_mutated_files_parse_or_fail_cleanly(data: st.DataObject) -> None:
    text = _text("take_down")
    pos = data.draw(st.integers(0, len(text) - 1))
    junk = data.draw(st.text(alphabet="UTNAXOb ,:\n#0123456789eventsAbTo", max_size=6))
    mutated = text[:pos] + junk + text[pos + data.draw(st.integers(0, 4)) :]
    try:
        act = action_from_text(mutated, "m.esec")
    except ChainError as exc:
        assert str(exc).startswith("m.esec:")
    else:
        assert act.chain.n_columns == len(act.events)


# ----------------------------------------------------------------------------- CLI


@pytest.fixture
def cli(monkeypatch: pytest.MonkeyPatch) -> object:
    # Only this module's command: the others are built by other modules of the project.
    monkeypatch.setattr(esec.cli, "COMMAND_MODULES", ("esec.cli.library",))
    return esec.cli.main


def test_cli_list(cli: object, capsys: pytest.CaptureFixture[str]) -> None:
    assert esec.cli.main(["library", "list", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == list(load_library())
    assert esec.cli.main(["library", "list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 36 and "put_on_top" in out[30] and "construct" in out[30]


def test_cli_show(cli: object, capsys: pytest.CaptureFixture[str]) -> None:
    assert esec.cli.main(["library", "show", "hide", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["format"] == "esec.chain/1" and doc["name"] == "hide"
    assert doc["columns"][5][1] == "A" and len(doc["events"]) == 8
    assert doc["group"] == "release-determined" and doc["title"].startswith("Put over")
    assert esec.cli.main(["library", "show", "push"]) == 0
    out = capsys.readouterr().out
    assert "tn 1,G" in out and "4) The hand starts pushing" in out


def test_cli_show_esec_prints_a_file_that_reads_back(cli: object, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # A template for a user's own --library-dir action: the printed file reads back as the
    # packaged action and passes `esec library check`.
    assert esec.cli.main(["library", "show", "chop", "--esec"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("format: esec.library/1\n")
    back = action_from_text(text, "chop.esec")
    assert back.chain.equals(action("chop").chain) and back.events == action("chop").events
    (tmp_path / "19_chop.esec").write_text(text)
    assert esec.cli.main(["library", "check", str(tmp_path)]) == 0
    capsys.readouterr()
    assert esec.cli.main(["library", "show", "chop", "--esec", "--json"]) == 2
    assert "not both" in capsys.readouterr().err


def test_cli_errors(cli: object, capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert esec.cli.main(["library", "show", "slice"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("esec: error: unknown library action 'slice'") and err.count("\n") == 1
    bad = tmp_path / "bad.esec"
    bad.write_text(_text().replace("columns: 6", "columns: 7"))
    assert esec.cli.main(["library", "check", str(bad)]) == 2
    assert f"{bad}:" in capsys.readouterr().err
    good = tmp_path / "good.esec"
    good.write_text(_text())
    assert esec.cli.main(["library", "check", str(good)]) == 0
    assert "ok: 1 library action valid" in capsys.readouterr().out
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "05_push.esec").write_text(_text())
    assert esec.cli.main(["library", "list", "--json", "--library", str(folder)]) == 0
    assert json.loads(capsys.readouterr().out) == ["push"]
    assert esec.cli.main(["library", "show", "push", "--library", str(folder)]) == 0
    assert "Push/Pull" in capsys.readouterr().out
    assert esec.cli.main(["library", "show", "lay", "--library", str(folder)]) == 2
    assert "unknown library action 'lay'; expected one of push" in capsys.readouterr().err
    assert esec.cli.main(["library", "frobnicate"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "frobnicate" in err
