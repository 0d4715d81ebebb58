"""``esec extract RECORDING [--json] [--sec] [--explain]`` and ``esec explain RECORDING``:
the ESEC (or SEC) of one recording, and what happens in it in words.

The table is laid out like the thesis' figures (row labels left, column numbers below),
followed by a legend of its symbols, the roles and how each was decided; ``--json`` prints
the ``esec.chain/1`` form plus ``how`` (how each role was decided) and ``changes`` (per
column: the rows that changed into it and its sentence). ``--explain`` (or ``esec
explain``) adds, per column, its frame, its sentence and the rows that changed.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import click

from esec.cli._common import (
    Source,
    Tuning,
    emit_json,
    graph_hand,
    json_option,
    read_checked,
    refuse_for_graphs,
    refuse_reader_options,
    source_options,
    strict_option,
    tuning_options,
    warn_graph,
)

if TYPE_CHECKING:  # the pipeline (numpy and all) loads when a command runs, not for --help
    from esec.chain import Extraction

__all__ = ["register", "text_from_extraction"]


def text_from_extraction(ex: Extraction, sec: bool = False, source: str = "",
                         explain: bool = False) -> str:
    """The table of the chain (or its SEC), its start frames, the legend of its symbols
    and the role report; with ``explain`` a sentence and the changed rows per column."""
    from esec.chain import sec_from_chain
    from esec.symbols import Symbol
    from esec.vocabulary import counted, explanation_lines, legend_lines

    chain = sec_from_chain(ex.chain) if sec else ex.chain
    kind = "SEC" if sec else "ESEC"
    head = f"{kind} of {source}" + (f" ({chain.name})" if chain.name else "")
    frames = " ".join(str(f) for f in chain.frames)
    text = (
        f"{head}: {counted(chain.n_columns, 'column')}\n\n{chain.to_table()}\n\n"
        f"column start frames: {frames}\n\nroles:\n{ex.roles.describe()}"
    )
    if explain:
        return text + "\n\n" + "\n".join(explanation_lines(chain))
    used = sorted({Symbol(int(v)) for v in set(chain.matrix.ravel().tolist())})
    return text + "\n\nlegend:\n" + "\n".join("  " + line for line in legend_lines(used))


@click.command("extract", short_help="print the ESEC (or SEC) of a recording")
@click.argument("recording", metavar="RECORDING")
@json_option("print the esec.chain/1 JSON form")
@click.option("--sec", is_flag=True, help="the SEC (touch rows only)")
@tuning_options()
@click.option("--hand", metavar="ID", help="the hand's object id (overrides the file); "
              "with --from: right, left or an object id; with --from maniac-graph: a "
              "segment id, or several separated by commas (one hand track)")
@click.option("--ground", metavar="ID", help="the ground's object id (with --from "
              "maniac-graph: a segment id)")
@source_options(hand=False)
@click.option("--explain", is_flag=True,
              help="per column: its frame, a sentence and the rows that changed")
@click.option("--esec", "as_library", is_flag=True,
              help="print the chain as a library file (esec.library/1) for --library-dir")
@click.option("--name", metavar="NAME",
              help="with --esec: the action's name (default: the recording's label, else "
                   "its file name)")
@strict_option
def extract(recording: str, as_json: bool, sec: bool, tuning: Tuning, ground: str | None,
            hand: str | None, source: Source, explain: bool, as_library: bool,
            name: str | None, strict: bool) -> int:
    """Compute the relations of every object pair, the fundamental objects (Hand, Ground,
    1, 2, 3) and the ESEC matrix of a recording (.json or .json.gz), or of a take folder
    with --from. The JSON form carries, per column, the rows that changed and a sentence
    ("changes"). --esec prints the chain as an action of your own library
    (esec.library/1, one sentence per column): save it as NAME.esec in a folder and give
    that folder to --library-dir of classify, predict, tree, cluster or grammar."""
    refuse_reader_options(source, include_hand=False)  # --hand names an id in a file too
    if as_library and (as_json or sec or explain):
        raise click.UsageError("--esec writes the ESEC library file; it takes none of "
                               "--json, --sec, --explain")
    if name is not None and not as_library:
        raise click.UsageError("--name names the action of --esec; give --esec too")
    from esec.chain import Extraction, extraction_from_recording, sec_from_chain
    from esec.tracker_noise import noise_from_recording
    from esec.vocabulary import column_changes

    take = None
    refuse_for_graphs(source, [("as_library", "--esec", "a library action is a full ESEC "
                                "and a key-frame chain has no static rows")])
    params = tuning.params()
    if source.fmt == "maniac-graph":
        return _extract_graph(recording, as_json, sec, params, graph_hand(hand), ground,
                              explain)
    if source.fmt:
        # A take folder: --hand picks the side; the Ground is the inferred plane.
        take, rec = replace(source, hand=hand).recording(recording)
        roles = {"ground": ground} if ground else {}
    else:
        rec = read_checked(recording, strict, params)
        roles = {k: v for k, v in (("hand", hand), ("ground", ground)) if v is not None}
    ex = extraction_from_recording(rec, params, roles or None)
    if take is not None and take.ground is not None and not ground:
        how = {**ex.roles.how, "ground": take.ground.how}
        ex = Extraction(ex.chain, replace(ex.roles, how=how))
    if take is not None and not take.hands and not hand:
        how = {**ex.roles.how, "hand": "inferred from the whole take (thesis Table 1)"}
        ex = Extraction(ex.chain, replace(ex.roles, how=how))
    elif take is not None:
        # The take declares no Hand: the reader chose this one (the recording says
        # "declared" only because the chosen hand is written into it).
        side = next((k for k, v in take.hands.items() if v == ex.roles.as_ids()["hand"]), None)
        chosen = (f"the take's {side} hand" if side else "this object") + (
            f" (--hand {hand})" if hand else " (--hand right, the default)")
        ex = Extraction(ex.chain, replace(ex.roles, how={**ex.roles.how, "hand": chosen}))
    if as_library:
        print(_library_text(ex, name or _action_name(rec.label, recording), recording,
                            tuning), end="")
        return 0
    noise = noise_from_recording(rec, params) if params.robust else None
    if as_json:
        chain = sec_from_chain(ex.chain) if sec else ex.chain
        doc = chain.to_dict()
        doc["how"] = {k: ex.roles.how.get(k) for k in ("hand", "ground", "1", "2", "3")}
        doc["changes"] = [c.to_dict() for c in column_changes(chain)]
        doc["noise"] = None if noise is None else noise.to_dict()
        emit_json(doc)
    else:
        print(text_from_extraction(ex, sec, rec.source, explain))
        if noise is not None:
            print(f"\n{noise.describe()}")
    return 0


def _action_name(label: str | None, path: str) -> str:
    """The recording's label, else its file name as a lower-case identifier."""
    import re
    from pathlib import Path

    if label:
        return label
    stem = Path(path).name.removesuffix(".gz").removesuffix(".json").lower()
    stem = re.sub(r"[^a-z0-9_]+", "_", stem).strip("_")
    return stem if re.match(r"[a-z]", stem) else f"action_{stem}".rstrip("_")


def _library_text(ex: Extraction, name: str, path: str, tuning: Tuning) -> str:
    """The esec.library/1 text of the extracted chain: one sentence per column, the source
    naming the recording and how it was extracted."""
    from esec import __version__
    from esec.library import action_from_chain, action_to_text
    from esec.vocabulary import column_changes

    how = f"esec extract {path} --profile {tuning.profile}, esec {__version__}"
    sentences = [c.sentence for c in column_changes(ex.chain)]
    return action_to_text(action_from_chain(ex.chain, name, sentences, how))


@click.command("explain", short_help="tell a recording's chain in words, column by column")
@click.argument("recording", metavar="RECORDING")
@click.option("--sec", is_flag=True, help="the SEC (touch rows only)")
@tuning_options()
@click.option("--hand", metavar="ID", help="the hand's object id (overrides the file)")
@click.option("--ground", metavar="ID", help="the ground's object id")
@strict_option
def explain(recording: str, sec: bool, tuning: Tuning, hand: str | None,
            ground: str | None, strict: bool) -> int:
    """Extract the chain of a recording and tell it column by column: the frame where the
    column starts, one sentence of what happened ("the hand lifts cube off table") and the
    rows that changed (tn H,1 N→T), after a legend of the symbols and who the roles are."""
    from esec.chain import extraction_from_recording, sec_from_chain
    from esec.vocabulary import counted, explanation_lines

    params = tuning.params()
    rec = read_checked(recording, strict, params)
    roles = {k: v for k, v in (("hand", hand), ("ground", ground)) if v is not None}
    ex = extraction_from_recording(rec, params, roles or None)
    chain = sec_from_chain(ex.chain) if sec else ex.chain
    kind = "SEC" if sec else "ESEC"
    print(f"{kind} of {rec.source}: {counted(chain.n_columns, 'column')}")
    print()
    print("\n".join(explanation_lines(chain)))
    return 0


def _extract_graph(folder: str, as_json: bool, sec: bool, params: Any,
                   hand: tuple[str, ...] | None, ground: str | None, explain: bool) -> int:
    """The chain of a MANIAC demonstration folder (kind ``sec+dsr``), its roles and what
    the reader decided (inferred hand and ground, fragments, SEC.dat)."""
    from esec.chain import Extraction, sec_from_chain
    from esec.keyframes import extraction_from_graph
    from esec.readers.maniac_graph import read_keyframe_graph
    from esec.vocabulary import column_changes

    ge = extraction_from_graph(read_keyframe_graph(folder), params, hand, ground)
    warn_graph(folder, ge.warnings)
    if as_json:
        chain = sec_from_chain(ge.chain) if sec else ge.chain
        doc = chain.to_dict()
        doc["how"] = {k: ge.roles.how.get(k) for k in ("hand", "ground", "1", "2", "3")}
        doc["hand_segments"] = list(ge.graph_roles.hand)
        doc["first_keyframe"] = ge.first_keyframe
        doc["changes"] = [c.to_dict() for c in column_changes(chain)]
        doc["notes"] = list(ge.notes)
        emit_json(doc)
        return 0
    print(text_from_extraction(Extraction(ge.chain, ge.roles), sec, folder, explain))
    print(f"\nframes: video frames from the first key frame, KeyFrame ID {ge.first_keyframe}; "
          f"the hand is segment(s) {', '.join(ge.graph_roles.hand)}")
    for note in ge.notes:
        print(f"note: {note}")
    return 0


def register(group: click.Group) -> None:
    group.add_command(extract)
    group.add_command(explain)
