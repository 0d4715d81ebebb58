"""Calibrated early prediction measured on one train/test pair of data sets.

Fits the belief (temperature), the decision threshold and the per-class similarity floors
by cross-validation on the training set only (esec.learn.calibrate), then reports on the
test set: whole-chain accuracy, the share of decisions taken at a belief >= 0.95 that are
right, the share of test recordings below their class' floor ("unknown"), and the
earliness/correctness curve over thresholds. Usage:

    python benchmarks/calibration.py TRAIN_DIR [TEST_DIR]   # one DIR: a 2/3 split of it
"""

from __future__ import annotations

import argparse

import numpy as np

from esec.learn.calibrate import (
    belief_from_scores,
    calibration_from_trajectories,
    curve_from_trajectories,
    cv_trajectories,
    decision_index,
    prefix_scores,
)
from esec.learn.classify import ChainClassifier
from esec.learn.samples import samples_from_dataset
from esec.learn.splits import monte_carlo_splits


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("train")
    parser.add_argument("test", nargs="?")
    parser.add_argument("--target", type=float, default=0.95)
    parser.add_argument("--floor-quantile", type=float, default=0.02)
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    train = samples_from_dataset(args.train, workers=args.workers)
    if args.test:
        test = samples_from_dataset(args.test, workers=args.workers)
    else:
        tr, te = monte_carlo_splits([s.label for s in train], 1, 2 / 3, 0)[0]
        train, test = [train[i] for i in tr], [train[i] for i in te]
    classes = sorted({s.label for s in train})
    trajs = cv_trajectories([s.chain for s in train], [s.label for s in train], classes,
                            False, 5, 0)
    cal = calibration_from_trajectories(trajs, len(classes), args.target, args.floor_quantile)
    print(f"fitted on {len(train)} training recordings: temperature {cal.temperature:.3f}, "
          f"threshold {cal.threshold:.4f} (CV precision {cal.cv_precision})")
    model = ChainClassifier().fit([s.chain for s in train], [s.label for s in train])
    index = {c: i for i, c in enumerate(classes)}
    rows = []
    right = unknown = hi_right = hi_n = 0
    for s in test:
        b = belief_from_scores(prefix_scores(model, s.chain), cal.temperature)
        cl = model.classify(s.chain)
        right += cl.label == s.label
        unknown += cl.similarity < cal.floors[index[cl.label]]
        d = decision_index(b, 0.95)
        if d is not None:
            hi_n += 1
            hi_right += classes[int(np.argmax(b[d]))] == s.label
        rows.append((index.get(s.label, -1), b, s.chain.accepted_frames, s.first, s.last,
                     index[cl.label]))
    n = len(test)
    print(f"test: {n} recordings; accuracy {100 * right / n:.1f}%; decisions at belief >= "
          f"0.95 right {hi_right}/{hi_n}; below the floor (unknown) {100 * unknown / n:.1f}%")
    print("| threshold | predicted correctly | P_F mean | decided early |")
    print("| --- | --- | --- | --- |")
    for p in curve_from_trajectories(rows, [0.5, 0.8, 0.9, 0.95, cal.threshold, 0.99]):
        mark = " (fitted)" if p.threshold == cal.threshold else ""
        pf = "-" if p.prediction_power_mean is None else f"{p.prediction_power_mean:.1f}%"
        print(f"| {p.threshold:.4f}{mark} | {100 * p.predicted_correctly:.1f}% | {pf} | "
              f"{100 * p.decided_early:.1f}% |")


if __name__ == "__main__":
    main()
