"""Simulated VR scenes against the theoretical library (thesis ch. 5, Fig. 5.19-5.28).

For every action of chapter 5, simulate N recordings, extract their ESEC and print per
class: the share whose ESEC equals the library matrix exactly, the share whose SEC (touch
rows, own columns) equals the library's SEC, the share whose nearest library chain (by the
similarity of thesis §4.7) is its own class among the ten chapter-5 actions and among all
35, the mean similarity to the own matrix, and the mean number of columns beside the
library's. Chains are extracted with the default parameter profile (``--profile NAME``:
one of ``esec.params.PROFILES``); ``--alignment dtw`` compares columns aligned by dynamic
time warping (``esec.compare.aligned_similarity_to_many``, the recognisers' default) instead
of by position (eq. 3-5, the default here). ``--param NAME=VALUE`` (repeatable, as on
the command line) changes one parameter of the profile, to measure a rule's trade-off on
the same scenes. ``--diagnose`` also aligns every chain with its
library chain (edit distance over columns, a column's cost the number of differing cells)
and prints per class the most frequent extra columns (by the changes that open them), the
library columns missed and the cells that differ in aligned columns. Usage: ``python
benchmarks/sim_vs_library.py [--per-class 30] [--seed 0] [--style mixed] [--tracker vr]
[--noise none] [--fps F] [--profile NAME] [--param NAME=VALUE] [--alignment position|dtw]
[--diagnose]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from dataclasses import fields

import numpy as np
import numpy.typing as npt

from esec.chain import ROW_LABELS, chain_from_recording, sec_from_chain
from esec.cli._common import Tuning
from esec.compare import ALIGNMENTS, aligned_similarity_to_many, similarity, stack_from_chains
from esec.errors import ParameterError
from esec.library import load_library
from esec.params import DEFAULT_PROFILE, PROFILES
from esec.sim import ACTIONS, simulate_action
from esec.symbols import spell

Matrix = npt.NDArray[np.int8]
#: Cost of an extra or a missing column in the alignment (a column differs in 6 of its 30
#: cells when one event is seen as two).
_GAP = 6


def alignment(got: Matrix, want: Matrix) -> list[tuple[int | None, int | None]]:
    """Columns of ``got`` and ``want`` (30 rows each) paired by the least total cost:
    ``(i, j)`` aligned, ``(i, None)`` extra in ``got``, ``(None, j)`` missed."""
    cost = np.sum(got[:, :, None] != want[:, None, :], axis=0)
    n, m = cost.shape
    d = np.zeros((n + 1, m + 1))
    d[:, 0] = np.arange(n + 1) * _GAP
    d[0, :] = np.arange(m + 1) * _GAP
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            d[i, j] = min(d[i - 1, j - 1] + cost[i - 1, j - 1], d[i - 1, j] + _GAP,
                          d[i, j - 1] + _GAP)
    out: list[tuple[int | None, int | None]] = []
    i, j = n, m
    while i > 0 or j > 0:
        if i > 0 and j > 0 and d[i, j] == d[i - 1, j - 1] + cost[i - 1, j - 1]:
            out.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif i > 0 and d[i, j] == d[i - 1, j] + _GAP:
            out.append((i - 1, None))
            i -= 1
        else:
            out.append((None, j - 1))
            j -= 1
    return out[::-1]


def _changes(m: Matrix, c: int) -> str:
    """The changes that open column ``c``, as ``row before>after``."""
    prev = m[:, max(c - 1, 0)]
    return ", ".join(f"{ROW_LABELS[r]} {spell(int(prev[r]))}>{spell(int(m[r, c]))}"
                     for r in np.flatnonzero(prev != m[:, c]))


def diagnose(got: Matrix, want: Matrix, tally: dict[str, Counter[str]]) -> None:
    """Add the differences of one chain from its library chain to ``tally``."""
    for i, j in alignment(got, want):
        if j is None and i is not None:
            tally["extra"][_changes(got, i)] += 1
        elif i is None and j is not None:
            tally["missed"][f"col {j}: {_changes(want, j)}"] += 1
        elif i is not None and j is not None:
            for r in np.flatnonzero(got[:, i] != want[:, j]):
                tally["cell"][f"col {j} {ROW_LABELS[r]}: {spell(int(got[r, i]))} for "
                              f"{spell(int(want[r, j]))}"] += 1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--per-class", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--noise", default="none", choices=["none", "low", "high"])
    ap.add_argument("--fps", type=float, default=None, help="default: drawn per scene")
    ap.add_argument("--style", default="mixed", choices=["a", "b", "mixed"])
    ap.add_argument("--tracker", default="vr", choices=["vr", "mocap", "rgbd"])
    ap.add_argument("--profile", default=None, choices=sorted(PROFILES))
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="change one parameter of the profile (repeatable)")
    ap.add_argument("--alignment", default="position", choices=list(ALIGNMENTS))
    ap.add_argument("--diagnose", action="store_true",
                    help="print the most frequent differences from the library chains")
    args = ap.parse_args()
    if args.per_class < 1:
        print(f"sim_vs_library.py: --per-class: expected a positive number of scenes, got "
              f"{args.per_class}", file=sys.stderr)
        raise SystemExit(2)
    name = DEFAULT_PROFILE if args.profile is None else args.profile
    try:
        params = Tuning(name, tuple(args.param)).params()
    except ParameterError as e:
        print(f"sim_vs_library.py: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    lib = load_library()
    ten = {a: lib[a].chain for a in ACTIONS}
    every = {name: act.chain for name, act in lib.items()}
    stack = stack_from_chains(list(every.values()))
    t0 = time.perf_counter()
    print(
        f"{'action':<11} {'ESEC =':>7} {'SEC =':>6} {'near10':>7} {'near35':>7} "
        f"{'sim':>6} {'cols':>6} {'lib':>4}  most frequent wrong nearest (of 35)"
    )
    totals = np.zeros(4)
    all_sims: list[float] = []
    notes: list[str] = []
    for a in ACTIONS:
        exact = sec_ok = near10 = near35 = 0
        cols: list[int] = []
        own: list[float] = []
        wrong: dict[str, int] = {}
        tally: dict[str, Counter[str]] = {key: Counter() for key in ("extra", "missed", "cell")}
        for k in range(args.per_class):
            rec = simulate_action(
                a,
                args.seed,
                args.noise,
                index=k,
                style=args.style,
                tracker=args.tracker,
                fps=args.fps,
            )
            ch = chain_from_recording(rec, params)
            cols.append(ch.n_columns)
            if args.diagnose:
                diagnose(ch.matrix, ten[a].matrix, tally)
            exact += ch.equals(ten[a])
            sec_ok += sec_from_chain(ch).equals(sec_from_chain(ten[a]))
            sims = (
                dict(zip(every, aligned_similarity_to_many(ch, stack).tolist(), strict=True))
                if args.alignment == "dtw"
                else {name: similarity(ch, c, alignment="position")
                      for name, c in every.items()}
            )
            own.append(sims[a])
            best10 = max(ACTIONS, key=lambda b: sims[b])
            best35 = max(sims, key=lambda b: sims[b])
            near10 += best10 == a
            near35 += best35 == a
            if best35 != a:
                wrong[best35] = wrong.get(best35, 0) + 1
        n = args.per_class
        totals += (exact, sec_ok, near10, near35)
        all_sims += own
        worst = max(wrong, key=lambda w: wrong[w]) if wrong else "-"
        print(
            f"{a:<11} {exact / n:>7.0%} {sec_ok / n:>6.0%} {near10 / n:>7.0%} "
            f"{near35 / n:>7.0%} {np.mean(own):>5.1f}% {np.mean(cols):>6.1f} "
            f"{ten[a].n_columns:>4}  {worst}"
        )
        if args.diagnose:
            notes.append(f"{a} ({args.per_class} scenes)")
            for key in ("extra", "missed", "cell"):
                notes += [f"  {key:<6} {v:>3}  {what}" for what, v in tally[key].most_common(4)]
    m = args.per_class * len(ACTIONS)
    print(
        f"{'all':<11} {totals[0] / m:>7.0%} {totals[1] / m:>6.0%} {totals[2] / m:>7.0%} "
        f"{totals[3] / m:>7.0%} {np.mean(all_sims):>5.1f}%"
    )
    changed = {f.name: getattr(params, f.name) for f in fields(params)
               if getattr(params, f.name) != getattr(PROFILES[name], f.name)}
    profile = (f"profile {name}" + "".join(f", {k}={v}" for k, v in changed.items())
               + f", alignment {args.alignment}")
    print(
        f"{m} recordings (style {args.style}, tracker {args.tracker}, noise {args.noise}, "
        f"{profile}) in {time.perf_counter() - t0:.1f} s"
    )
    if notes:
        print("\nDifferences from the library chain (scenes with each; columns aligned by "
              "edit distance):")
        print("\n".join(notes))


if __name__ == "__main__":
    main()
