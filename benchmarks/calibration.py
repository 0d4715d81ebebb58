"""Calibrated early prediction (esec.learn.calibrate) measured on held-out data.

Two measurements, each on recordings the fitted parameters never saw:

- ``held-out DIR``: a stratified split of DIR (``--train-fraction`` per class, seed
  ``--seed``); the calibrated predictor is fitted on the training part only (temperature,
  threshold and floors by cross-validation inside it) and run on the other part. Prints the
  fitted parameters, how many decisions were taken at a belief >= ``--belief`` and how many
  of them are right, and the early answers beside the thesis' rule.
- ``open-set DIR``: each class in turn (or ``--leave CLASS``) is left out of training; the
  predictor is fitted on the other classes' recordings and run on the left-out class'
  recordings. Prints the share answered "unknown" per left-out class and overall, and, as
  the price, the share of in-distribution held-out recordings answered "unknown".

    python benchmarks/calibration.py held-out DIR [--belief 0.95]
    python benchmarks/calibration.py open-set DIR [--leave CLASS]
    python benchmarks/calibration.py summary EVALUATE.json...   # `esec evaluate --json` files

``summary`` prints one markdown row per file: accuracy, predicted correctly, its share of
the accuracy, mean P_F of the right early answers, the share answered "unknown" and the
share decided before the end (from the file's ``recordings``).

Library code prints nothing; this script prints its figures (markdown tables).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from esec.learn.calibrate import UNKNOWN
from esec.learn.chain_method import ChainMethod
from esec.learn.samples import Sample, samples_from_dataset
from esec.learn.splits import monte_carlo_splits


def _fit(train: Sequence[Sample], rule: str = "calibrated") -> ChainMethod:
    return ChainMethod(rule=rule).fit(list(train))


def held_out(samples: Sequence[Sample], fraction: float, seed: int, belief: float) -> None:
    tr, te = monte_carlo_splits([s.label for s in samples], 1, fraction, seed)[0]
    train, test = [samples[i] for i in tr], [samples[i] for i in te]
    model = _fit(train)
    p = model.predictor_
    print(f"trained on {len(train)} recordings, tested on {len(test)} held out")
    print(f"fitted on the training part only: temperature {p.temperature_:.4f}, threshold "
          f"{p.threshold_:.4f} (cross-validated precision {p.cv_precision_}), floors "
          + ", ".join(f"{c} {f:.1f}%" for c, f in p.floors_.items()))
    thesis = _fit(train, "thesis")
    hi = hi_right = early = early_right = unknown = 0
    t_right, t_power = 0, 0.0
    powers = []
    for s in test:
        pr = model.predict_early(s)
        if pr.rule == "belief":
            early += 1
            early_right += pr.label == s.label
        if pr.label == UNKNOWN:
            unknown += 1
        if pr.label == s.label:
            powers.append(pr.prediction_power)
        # Every column whose top belief reached ``belief`` before the decision: the
        # decision that a threshold of ``belief`` would have taken.
        for b in pr.beliefs:
            probs = b.probabilities or {}
            top = max(probs, key=lambda c: probs[c]) if probs else None
            if top is not None and probs[top] >= belief:
                hi += 1
                hi_right += top == s.label
                break
        tp = thesis.predict_early(s)
        t_right += tp.label == s.label
        t_power += tp.prediction_power if tp.label == s.label else 0.0
    n = len(test)
    print()
    print("| measure | value |")
    print("| --- | --- |")
    print(f"| decisions at belief >= {belief} | {hi} of {n} recordings |")
    print(f"| ... of them right | {hi_right} ({100 * hi_right / max(1, hi):.1f}%) |")
    print(f"| decided early by the fitted threshold | {early}, right {early_right} "
          f"({100 * early_right / max(1, early):.1f}%) |")
    print(f"| answered unknown | {unknown} |")
    print(f"| calibrated: predicted correctly | {100 * len(powers) / n:.1f}%, mean P_F "
          f"{np.mean(powers) if powers else 0:.1f}% |")
    print(f"| thesis' rule: predicted correctly | {100 * t_right / n:.1f}%, mean P_F "
          f"{t_power / max(1, t_right):.1f}% |")


def open_set(samples: Sequence[Sample], leave: str | None, fraction: float, seed: int) -> None:
    classes = sorted({s.label for s in samples})
    out = [leave] if leave else classes
    print("| left out | its recordings | answered unknown | known held out answered unknown |")
    print("| --- | --- | --- | --- |")
    total = total_unknown = known_n = known_unknown = 0
    for c in out:
        rest = [s for s in samples if s.label != c]
        tr, te = monte_carlo_splits([s.label for s in rest], 1, fraction, seed)[0]
        model = _fit([rest[i] for i in tr])
        novel = [s for s in samples if s.label == c]
        u = sum(model.predict_early(s).label == UNKNOWN for s in novel)
        ku = sum(model.predict_early(rest[i]).label == UNKNOWN for i in te)
        total += len(novel)
        total_unknown += u
        known_n += len(te)
        known_unknown += ku
        print(f"| {c} | {len(novel)} | {u} ({100 * u / len(novel):.0f}%) | "
              f"{ku} of {len(te)} ({100 * ku / max(1, len(te)):.0f}%) |")
    print(f"| all | {total} | {total_unknown} ({100 * total_unknown / max(1, total):.1f}%) | "
          f"{known_unknown} of {known_n} ({100 * known_unknown / max(1, known_n):.1f}%) |")


def summary(paths: Sequence[str]) -> None:
    import json

    print("| file | rule | accuracy | predicted correctly | of accuracy | P_F mean | unknown "
          "| decided before the end |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for path in paths:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        recs = doc["recordings"]
        n = max(1, len(recs))
        unknown = sum(r["predicted"] == UNKNOWN for r in recs) / n
        early = sum(r["decided_by"] not in ("end", "floor") for r in recs) / n
        acc, pc, pf = doc["accuracy"], doc["predicted_correctly"], doc["prediction_power_mean"]
        print(f"| {path} | {doc['setup'].get('rule')} | {100 * acc:.1f}% | {100 * pc:.1f}% | "
              f"{100 * pc / acc if acc else 0:.0f}% | "
              f"{'-' if pf is None else f'{100 * pf:.1f}%'} | {100 * unknown:.1f}% | "
              f"{100 * early:.1f}% |")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("mode", choices=["held-out", "open-set", "summary"])
    parser.add_argument("dataset", nargs="+", help="DIR, or evaluate JSON files (summary)")
    parser.add_argument("--belief", type=float, default=0.95)
    parser.add_argument("--leave", default=None, help="open-set: the one class to leave out")
    parser.add_argument("--train-fraction", type=float, default=2 / 3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    if args.mode == "summary":
        summary(args.dataset)
        return
    samples = samples_from_dataset(args.dataset[0], workers=args.workers)
    if args.mode == "held-out":
        held_out(samples, args.train_fraction, args.seed, args.belief)
    else:
        open_set(samples, args.leave, args.train_fraction, args.seed)


if __name__ == "__main__":
    main()
