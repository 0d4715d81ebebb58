"""Simulated VR scenes against the theoretical library (thesis ch. 5, Fig. 5.19-5.28).

For every action of chapter 5, simulate N recordings, extract their ESEC and print per
class: the share whose ESEC equals the library matrix exactly, the share whose SEC (touch
rows, own columns) equals the library's SEC, the share whose nearest library chain (by the
similarity of thesis §4.7) is its own class among the ten chapter-5 actions and among all
35, the mean similarity to the own matrix, and the mean number of columns beside the
library's. Chains are extracted with the default parameter profile (``--profile NAME``:
one of ``esec.params.PROFILES``). Usage: ``python benchmarks/sim_vs_library.py
[--per-class 30] [--seed 0] [--style mixed] [--tracker vr] [--noise none] [--fps F]
[--profile NAME]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from esec.chain import chain_from_recording, sec_from_chain
from esec.compare import similarity
from esec.library import load_library
from esec.params import DEFAULT_PROFILE, PROFILES
from esec.sim import ACTIONS, simulate_action


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--per-class", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--noise", default="none", choices=["none", "low", "high"])
    ap.add_argument("--fps", type=float, default=None, help="default: drawn per scene")
    ap.add_argument("--style", default="mixed", choices=["a", "b", "mixed"])
    ap.add_argument("--tracker", default="vr", choices=["vr", "mocap", "rgbd"])
    ap.add_argument("--profile", default=None, choices=sorted(PROFILES))
    args = ap.parse_args()
    params = PROFILES[DEFAULT_PROFILE if args.profile is None else args.profile]
    lib = load_library()
    ten = {a: lib[a].chain for a in ACTIONS}
    every = {name: act.chain for name, act in lib.items()}
    t0 = time.perf_counter()
    print(
        f"{'action':<11} {'ESEC =':>7} {'SEC =':>6} {'near10':>7} {'near35':>7} "
        f"{'sim':>6} {'cols':>6} {'lib':>4}  most frequent wrong nearest (of 35)"
    )
    totals = np.zeros(4)
    all_sims: list[float] = []
    for a in ACTIONS:
        exact = sec_ok = near10 = near35 = 0
        cols: list[int] = []
        own: list[float] = []
        wrong: dict[str, int] = {}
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
            exact += ch.equals(ten[a])
            sec_ok += sec_from_chain(ch).equals(sec_from_chain(ten[a]))
            sims = {name: similarity(ch, c) for name, c in every.items()}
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
    m = args.per_class * len(ACTIONS)
    print(
        f"{'all':<11} {totals[0] / m:>7.0%} {totals[1] / m:>6.0%} {totals[2] / m:>7.0%} "
        f"{totals[3] / m:>7.0%} {np.mean(all_sims):>5.1f}%"
    )
    profile = f"profile {args.profile or DEFAULT_PROFILE}"
    print(
        f"{m} recordings (style {args.style}, tracker {args.tracker}, noise {args.noise}, "
        f"{profile}) in {time.perf_counter() - t0:.1f} s"
    )


if __name__ == "__main__":
    main()
