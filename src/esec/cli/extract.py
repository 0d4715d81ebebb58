"""``esec extract RECORDING [--json] [--sec]``: the ESEC (or SEC) of one recording.

The table is laid out like the thesis' figures (row labels left, column numbers below),
followed by the roles and how each was decided; ``--json`` prints the ``esec.chain/1`` form.
"""

from __future__ import annotations

from dataclasses import replace

import click

from esec.chain import Extraction, extraction_from_recording, sec_from_chain
from esec.cli._common import Source, Tuning, emit_json, json_option, source_options, tuning_options

__all__ = ["register", "text_from_extraction"]


def text_from_extraction(ex: Extraction, sec: bool = False, source: str = "") -> str:
    """The table of the chain (or its SEC), its start frames and the role report."""
    chain = sec_from_chain(ex.chain) if sec else ex.chain
    kind = "SEC" if sec else "ESEC"
    head = f"{kind} of {source}" + (f" ({chain.name})" if chain.name else "")
    frames = " ".join(str(f) for f in chain.frames)
    return (
        f"{head}: {chain.n_columns} columns\n\n{chain.to_table()}\n\n"
        f"column start frames: {frames}\n\nroles:\n{ex.roles.describe()}"
    )


@click.command("extract", short_help="print the ESEC (or SEC) of a recording")
@click.argument("recording", metavar="RECORDING")
@json_option("print the esec.chain/1 JSON form")
@click.option("--sec", is_flag=True, help="the SEC (touch rows only)")
@tuning_options()
@click.option("--hand", metavar="ID", help="the hand's object id (overrides the file); "
              "with --from: right, left or an object id")
@click.option("--ground", metavar="ID", help="the ground's object id")
@source_options(hand=False)
def extract(recording: str, as_json: bool, sec: bool, tuning: Tuning, ground: str | None,
            hand: str | None, source: Source) -> int:
    """Compute the relations of every object pair, the fundamental objects (Hand, Ground,
    1, 2, 3) and the ESEC matrix of a recording (.json or .json.gz), or of a take folder
    with --from."""
    take = None
    params = tuning.params()
    if source.fmt:
        # A take folder: --hand picks the side; the Ground is the inferred plane.
        take, rec = replace(source, hand=hand).recording(recording)
        roles = {"ground": ground} if ground else {}
    else:
        from esec.recording import read_recording

        rec = read_recording(recording)
        roles = {k: v for k, v in (("hand", hand), ("ground", ground)) if v is not None}
    ex = extraction_from_recording(rec, params, roles or None)
    if take is not None and take.ground is not None and not ground:
        how = {**ex.roles.how, "ground": take.ground.how}
        ex = Extraction(ex.chain, replace(ex.roles, how=how))
    if take is not None and not take.hands and not hand:
        how = {**ex.roles.how, "hand": "inferred from the whole take (thesis Table 1)"}
        ex = Extraction(ex.chain, replace(ex.roles, how=how))
    if as_json:
        chain = sec_from_chain(ex.chain) if sec else ex.chain
        doc = chain.to_json()
        doc["how"] = {k: ex.roles.how.get(k) for k in ("hand", "ground", "1", "2", "3")}
        emit_json(doc)
    else:
        print(text_from_extraction(ex, sec, rec.source))
    return 0


def register(group: click.Group) -> None:
    group.add_command(extract)
