"""``esec grammar``: the grammar of thesis Appendix A learned from the library, with its
transition probabilities beside the thesis' Table 3."""

from __future__ import annotations

import click

from esec.cli._common import LibrarySource, emit_json, json_option, library_folder_option
from esec.grammar import Grammar, table3_comparison, thesis_alphabet_from_chain

__all__ = ["register", "table_text"]


def table_text(grammar: Grammar) -> str:
    """Every rule with our probability (and count) beside Table 3's; "-" where a side has
    no such rule."""
    lines = [f"{'from':>4}    {'to':<4}  {'thesis':>7}  {'ours':>7}  {'count':>5}"]
    previous = ""
    for row in table3_comparison(grammar):
        if previous and row.source != previous:
            lines.append("")
        previous = row.source
        thesis = "-" if row.thesis is None else f"{row.thesis:.4f}"
        ours = "-" if row.ours is None else f"{row.ours:.4f}"
        lines.append(f"{row.source:>4} -> {row.target:<4}  {thesis:>7}  {ours:>7}  "
                     f"{row.count:>5}")
    return "\n".join(lines)


@click.command("grammar",
               short_help="transition grammar (CFG/PCFG) learned from the library, beside "
               "Table 3")
@click.option("--thesis-alphabet", is_flag=True,
              help="count To, Bo, ArT as Ab, Be, Ar (the alphabet of Table 3)")
@json_option("print rules, counts, probabilities and Table 3 as JSON")
@library_folder_option
def grammar(thesis_alphabet: bool, as_json: bool, library: LibrarySource) -> int:
    """Learn the row-wise column-to-column transition rules and their probabilities from
    the library (thesis Appendix A) and print them beside the thesis' Table 3."""
    chains = library.chains()
    if thesis_alphabet:
        chains = [thesis_alphabet_from_chain(c) for c in chains]
    learned = Grammar().fit(chains)
    if as_json:
        emit_json(learned.to_dict(), indent=1)
        return 0
    doc = learned.to_dict()
    print(f"grammar of {learned.n_chains_} chains (thesis Appendix A)")
    for aspect, symbols in doc["start"].items():
        print(f"  start rule, {aspect} rows: st -> {' | '.join(symbols)}")
    print()
    print(table_text(learned))
    return 0


def register(group: click.Group) -> None:
    group.add_command(grammar)
