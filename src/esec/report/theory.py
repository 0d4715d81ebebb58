"""``docs/theory.md``: esec's analyses of the ideal library beside the thesis' numbers.

Every figure the thesis prints about its 35 ideal chains (§5.2, §5.3, §5.4.1, Fig. 9,
Appendix A Table 3) is recomputed from the library and set beside the printed value, with
a sentence on each difference and its likely cause.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Final

import numpy as np

from esec.chain import Chain, sec_from_chain
from esec.compare import similarity
from esec.fileio import atomic_write_text
from esec.grammar import (
    THESIS_RULES,
    THESIS_TABLE3,
    Grammar,
    table3_comparison,
    thesis_alphabet_from_chain,
)
from esec.learn.cluster import (
    Clustering,
    clustering_from_chains,
    clustering_from_similarity,
    plot_dendrograms,
)
from esec.learn.tree import PredictionTree, tree_from_chains
from esec.library import LibraryAction
from esec.symbols import parse_symbol
from esec.thesis import AR_TRANSITIONS, LIBRARY

__all__ = ["theory_markdown", "write_theory"]

#: What the thesis prints about its ideal library (cited in :mod:`esec.thesis`).
THESIS: Final = LIBRARY
#: The dendrogram figure the page shows, written beside it.
DENDROGRAM: Final = "dendrogram.png"


def _fmt_counts(counts: Mapping[int, int]) -> str:
    return ", ".join(f"{n} at {c}" for c, n in counts.items()) or "none"


def _groups_of_twins(tree: PredictionTree) -> list[tuple[str, ...]]:
    seen: set[str] = set()
    groups: list[tuple[str, ...]] = []
    for name, a in tree.actions.items():
        if not a.distinguishable and name not in seen:
            # Twins told apart later (this chain is a prefix of theirs) are not listed.
            group = tuple(sorted({name, *(t for t in a.twins
                                          if not tree.actions[t].distinguishable)}))
            seen.update(group)
            groups.append(group)
    return groups


def _prediction_section(esec: PredictionTree, sec: PredictionTree,
                        chains: Sequence[Chain], kinds: Mapping[str, str]) -> list[str]:
    n = len(esec.actions)
    t_counts = THESIS.unique_per_column
    longest = max(chains, key=lambda c: c.n_columns)
    longest_names = ", ".join(c.name for c in chains if c.n_columns == longest.n_columns)
    out = [
        "## Prediction (thesis §4.10, §5.4.1, Fig. 9)",
        "",
        "Command: `esec tree` and `esec tree --sec`. E counts columns from 1; an action "
        "never alone in its set has E = N and P_E = 0 and counts in the mean with 0 "
        "(`docs/spec-notes.md`, \"Prediction event\").",
        "",
        "| quantity | thesis | esec |",
        "| --- | --- | --- |",
        f"| ESEC: actions told apart | {THESIS.esec_distinguishable}/35 | "
        f"{esec.distinguishable}/{n} |",
        f"| SEC: actions told apart | {THESIS.sec_distinguishable}/35 | "
        f"{sec.distinguishable}/{n} |",
        f"| ESEC: mean P_E | {THESIS.esec_mean_pe:.2f} % | "
        f"{esec.mean_prediction_power:.2f} % |",
        f"| SEC: mean P_E | {THESIS.sec_mean_pe:.2f} % | {sec.mean_prediction_power:.2f} % |",
        f"| ESEC: columns needed to tell all apart | {THESIS.columns_needed} | "
        f"{esec.columns_needed} |",
        f"| ESEC: actions unique at column | {_fmt_counts(t_counts)} | "
        f"{_fmt_counts(esec.unique_per_column())} |",
        f"| SEC: actions unique at column | (not printed) | "
        f"{_fmt_counts(sec.unique_per_column())} |",
        f"| longest chain | {THESIS.max_columns} columns ({THESIS.max_columns_action}) | "
        f"{longest.n_columns} columns ({longest_names}) |",
        "",
    ]
    # ESEC: told apart.
    if esec.distinguishable == THESIS.esec_distinguishable == n:
        out.append("- *ESEC, actions told apart*: as in the thesis, every action's ESEC "
                   "becomes unique before it ends.")
    else:
        groups = "; ".join(", ".join(g) for g in _groups_of_twins(esec))
        out.append(f"- *ESEC, actions told apart*: {esec.distinguishable} instead of 35; not "
                   f"told apart: {groups}. These chains share every column with another "
                   "chain, an authoring gap in the library.")
    # SEC: told apart.
    parts = []
    for g in _groups_of_twins(sec):
        if len(g) == 1:
            longer = ", ".join(sec.actions[g[0]].twins)
            parts.append(f"{{{g[0]}}} (a prefix of {longer})")
        else:
            parts.append("{" + ", ".join(g) + "}")
    listed = "; ".join(parts) or "none"
    cut_chop = ""
    by_name = {c.name: c for c in chains}
    if "cut" in by_name and "chop" in by_name:
        cut, chop = sec_from_chain(by_name["cut"]), sec_from_chain(by_name["chop"])
        s = similarity(cut, chop, sec=True, alignment="position")
        cut_chop = (
            " As in the thesis (§5.3), the SECs of cut and chop are identical."
            if s == 100 else
            " The thesis (§5.3) says the theoretical SECs of cut and chop are identical; "
            f"ours differ (SEC similarity {s:.1f} %, {cut.n_columns} against "
            f"{chop.n_columns} SEC columns): the chop transcribed from Fig. 5.19 has touch "
            "events that the cut of Fig. 5.20 lacks (`esec library show chop`)."
        )
    out.append(
        f"- *SEC, actions told apart*: {sec.distinguishable} instead of 25. The SEC groups "
        f"that never split are {listed}. The thesis does not list its ten, so the "
        "difference cannot be traced action by action; the likely causes are the 25 "
        "authored chains (only the ten of Chapter 5 are printed, and authored hand-only "
        "actions that differ only in space share their touch rows) and the SEC itself: "
        "esec derives it from the ESEC (touch rows, repeated columns removed), while the "
        "thesis' SEC analysis reproduces its older study [43] (§5.2), whose tables need "
        f"not be the touch rows of its ESECs.{cut_chop}"
    )
    # Mean P_E.
    told = [a.prediction_power for a in sec.actions.values() if a.distinguishable]
    told_mean = sum(told) / len(told) if told else 0.0
    order = ("holds (ESEC earlier)" if esec.mean_prediction_power > sec.mean_prediction_power
             else "does not hold")
    out.append(
        f"- *Mean P_E*: ESEC {esec.mean_prediction_power:.2f} % against "
        f"{THESIS.esec_mean_pe:.2f} %, SEC {sec.mean_prediction_power:.2f} % against "
        f"{THESIS.sec_mean_pe:.2f} %. The ordering the thesis "
        f"reports {order}. P_E depends on the column at which each chain first differs "
        "and on its length, and the authored chains are not the thesis' unpublished ones. "
        f"{n - sec.distinguishable} of our SEC actions are never told apart (thesis: "
        f"{35 - THESIS.sec_distinguishable}) and count with 0 %; over the SEC "
        f"actions told apart the mean is {told_mean:.2f} %."
    )
    # Columns needed and per-column counts.
    ours_cols = esec.unique_per_column()
    first = min(ours_cols, default=1)
    after4 = max((n for n in esec.root.walk() if n.depth == 4), key=lambda n: len(n.members),
                 default=None)
    big = (f" After column 4 the largest set still together has {len(after4.members)} "
           f"actions ({', '.join(after4.members)})." if after4 and len(after4.members) > 1
           else "")
    out.append(
        f"- *Columns needed and per-column counts*: the thesis needs {THESIS.columns_needed} "
        "columns "
        f"({_fmt_counts(t_counts)}; columns 1, 2, 6 and 7 tell nothing apart); esec needs "
        f"{esec.columns_needed} ({_fmt_counts(ours_cols)}). Neither tells anything apart "
        f"before column {first}: all chains share their first {first - 1} column(s)."
        f"{big} The thesis does not print its tree's sets, so the "
        "counts cannot be matched set by set; the 25 authored chains decide most splits."
    )
    out.append("")
    out.append("### Per action")
    out.append("")
    out.append("| no | action | group/subgroup | ESEC E/N | ESEC P_E | SEC E/N | SEC P_E |")
    out.append("| --- | --- | --- | --- | --- | --- | --- |")
    for k, (name, a) in enumerate(esec.actions.items(), start=1):
        b = sec.actions[name]
        flag_a = "" if a.distinguishable else " (never)"
        flag_b = "" if b.distinguishable else " (never)"
        out.append(
            f"| {k} | {name} | {kinds.get(name, '')} | {a.column}/{a.columns}{flag_a} | "
            f"{a.prediction_power:.2f} | {b.column}/{b.columns}{flag_b} | "
            f"{b.prediction_power:.2f} |"
        )
    out.append("")
    return out


def _cluster_section(esec: Clustering, sec: Clustering, kinds: Mapping[str, str]) -> list[str]:
    def rows(cl: Clustering) -> list[str]:
        lines = ["| cluster | members | subgroups |", "| --- | --- | --- |"]
        for k, members in enumerate(cl.clusters(), start=1):
            subgroups = sorted({kinds.get(m, "?") for m in members})
            lines.append(f"| {k} | {', '.join(members)} | {', '.join(subgroups)} |")
        return lines

    # The same tree on the distance as printed (mean d up to √3), for comparison.
    printed = 100 * (1 - np.clip((1 - esec.similarity / 100) * math.sqrt(3), 0, 1))
    esec_printed = clustering_from_similarity(printed, esec.names)
    zero_e = esec.zero_distance_pairs()
    zero_s = sec.zero_distance_pairs()
    largest = max(esec.clusters(), key=len)
    out = [
        "## Clustering (thesis §4.8, §5.2, Fig. 6)",
        "",
        "Command: `esec cluster [--sec] [--plot FILE.png]`. Complete linkage on "
        "1 − Sim/100, cut at 0.5 (join below 0.5). Sim is normalised (d/√3, "
        "`docs/spec-notes.md`, \"Similarity normalisation\"); for SECs d/1 is the printed "
        "formula itself. The dendrograms (like Fig. 6) are in `dendrogram.png`, written "
        "beside this page by `esec theory` (or alone by `esec cluster --plot FILE.png`).",
        "",
        f"![ESEC and SEC dendrograms]({DENDROGRAM})",
        "",
        "| quantity | thesis | esec |",
        "| --- | --- | --- |",
        f"| ESEC clusters at 0.5 | 6 coloured groups (Fig. 6) | {len(esec.clusters())} |",
        f"| ESEC clusters at 0.5, distance as printed (no /√3) | 6 coloured groups | "
        f"{len(esec_printed.clusters())} |",
        f"| SEC clusters at 0.5 | 6 coloured groups: release-determined + take down, "
        f"break, destroy, rearrange, a mix, pouring | {len(sec.clusters())} |",
        f"| ESEC pairs at distance 0 | none | {len(zero_e)} |",
        f"| SEC pairs at distance 0 | some (short bars in Fig. 6) | {len(zero_s)} |",
        "",
        f"- *Distance 0*: the thesis finds zero-distance pairs only among SECs; esec finds "
        f"{len(zero_e)} among ESECs and {len(zero_s)} among SECs (the SEC groups never "
        "told apart in the prediction tree). "
        + ("This agrees with the thesis." if not zero_e and zero_s else
           "This differs from the thesis because of the library's chains."),
        f"- *Cluster count*: our ESEC tree at 0.5 is coarser than Fig. 6: its largest "
        f"cluster holds {len(largest)} of {len(esec.names)} actions. Dividing d by √3 "
        "shrinks every ESEC distance, so more merges fall below 0.5; with the distance as "
        f"printed the same tree cuts into {len(esec_printed.clusters())} clusters. The "
        "thesis' groups are colours in a picture, not listed, and its 25 unpublished "
        "chains differ from ours, so the grouping can only be compared by eye "
        "(`esec cluster --plot`).",
        "",
        "### ESEC clusters",
        "",
        *rows(esec),
        "",
        "### ESEC clusters, distance as printed",
        "",
        *rows(esec_printed),
        "",
        "### SEC clusters",
        "",
        *rows(sec),
        "",
    ]
    return out


def _grammar_section(chains: Sequence[Chain], transcribed: set[str]) -> list[str]:
    merged_chains = [thesis_alphabet_from_chain(c) for c in chains]
    merged = Grammar().fit(merged_chains)
    raw = Grammar().fit(chains)
    comparison = table3_comparison(merged)
    only_thesis = [r for r in comparison if r.thesis is not None and r.count == 0]
    only_ours = [r for r in comparison if r.thesis is None and r.count > 0]
    per_chain = {c.name: Grammar().fit([c]).counts_ for c in merged_chains}

    def users(source: str, target: str) -> str:
        a, b = int(parse_symbol(source)), int(parse_symbol(target))
        names = [n for n, counts in per_chain.items() if counts[a, b]]
        marked = [f"{n}*" if n in transcribed else n for n in names]
        return f"{source}→{target} ({', '.join(marked)})"

    from_thesis = sum(1 for r in only_ours
                      if any(per_chain[n][int(parse_symbol(r.source)),
                                          int(parse_symbol(r.target))]
                             for n in transcribed))
    ar_total = int(merged.counts_[int(parse_symbol("Ar"))].sum())
    out = [
        "## Grammar (thesis Appendix A, eq. 12, Table 3)",
        "",
        "Command: `esec grammar --thesis-alphabet` (this table) or `esec grammar` (our full "
        "alphabet). Eq. 9 has no To, Bo, ArT, so for the comparison they are counted as "
        "Ab, Be, Ar. Probabilities are counts over all transitions from the symbol, pooled "
        "over the 30 rows; `tr` is not counted (footnote 4).",
        "",
        f"- The thesis counts {AR_TRANSITIONS} transitions from Ar (l. 1425); esec counts "
        f"{ar_total} "
        f"over {merged.n_chains_} chains (To/Bo/ArT merged).",
        f"- Rules in Table 3 that our library never uses ({len(only_thesis)}): "
        + (", ".join(f"{r.source}→{r.target}" for r in only_thesis) or "none")
        + ". These come from the thesis' unpublished chains.",
        f"- Rules our library uses that Table 3 lacks ({len(only_ours)}; actions using "
        "them, * = transcribed from a Chapter 5 figure): "
        + ("; ".join(users(r.source, r.target) for r in only_ours) or "none") + ". "
        f"{from_thesis} of them occur in the transcribed figures, i.e. the thesis' own "
        "matrices (as we read them) use transitions its Table 3 does not list; the rest "
        "come from the authored chains.",
        "- Table 3 itself has two rows that do not sum to 1 (U 1.0048; MA 1.1136, whose "
        "HT, FMT and GC cells repeat the S row) and three cells that eq. 12 does not "
        "allow (In→Be, Sa→O, MA→FMT); we print the table as transcribed.",
        f"- Our full alphabet adds {sum(1 for s in raw.symbols() if s.name not in THESIS_RULES)} "
        "left sides (To, Bo, ArT) that eq. 9 does not have.",
        "",
        "| rule | thesis | esec | count |",
        "| --- | --- | --- | --- |",
    ]
    for r in comparison:
        thesis = "–" if r.thesis is None else f"{r.thesis:.4f}"
        ours = "–" if r.ours is None else f"{r.ours:.4f}"
        out.append(f"| {r.source} → {r.target} | {thesis} | {ours} | {r.count} |")
    sums = [f"{source} {sum(row.values()):.4f}" for source, row in THESIS_TABLE3.items()]
    out += ["", "Row sums of the printed Table 3: " + ", ".join(sums) + ".", ""]
    return out


def theory_markdown(actions: Sequence[LibraryAction],
                    source: str = "the packaged library") -> str:
    """The whole ``docs/theory.md`` for the library ``actions``."""
    chains = [a.chain for a in actions]
    kinds = {a.name: f"{a.group}/{a.subgroup}" for a in actions}
    transcribed = {a.name for a in actions if a.source.startswith("thesis")}
    esec_tree = tree_from_chains(chains)
    sec_tree = tree_from_chains(chains, sec=True)
    lines = [
        "# The ideal library beside the thesis",
        "",
        "Generated by `esec theory --out docs/theory.md` from "
        f"{source} ({len(chains)} chains); do not edit by hand. Thesis numbers are "
        "quoted with the line of the thesis' text they come from (see `esec.thesis`).",
        "",
    ]
    lines += _prediction_section(esec_tree, sec_tree, chains, kinds)
    lines += _cluster_section(clustering_from_chains(chains),
                              clustering_from_chains(chains, sec=True), kinds)
    lines += _grammar_section(chains, transcribed)
    return "\n".join(lines).rstrip() + "\n"


def write_theory(path: str | os.PathLike[str], actions: Sequence[LibraryAction],
                 source: str = "the packaged library") -> str:
    """Write :func:`theory_markdown` to ``path`` atomically, and the dendrograms it shows
    to ``dendrogram.png`` beside it (the page links that file, so it is never left
    pointing at nothing); returns the text."""
    text = theory_markdown(actions, source)
    chains = [a.chain for a in actions]
    figure = Path(path).parent / DENDROGRAM
    plot_dendrograms([clustering_from_chains(chains), clustering_from_chains(chains, sec=True)],
                     figure)
    atomic_write_text(path, text)
    return text
