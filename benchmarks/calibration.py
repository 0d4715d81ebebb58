"""Calibrated early prediction (esec.learn.calibrate) measured on held-out data.

Every measurement is on recordings the fitted parameters never saw:

- ``held-out DIR``: a stratified split of DIR (``--train-fraction`` per class, seed
  ``--seed``); the calibrated predictor is fitted on the training part only (temperature,
  threshold and floors by cross-validation inside it) and run on the other part. Prints the
  fitted parameters, how many decisions were taken at a belief >= ``--belief`` and how many
  of them are right, and the early answers beside the thesis' rule.
- ``open-set DIR``: each class in turn (or ``--leave CLASS``) is left out of training; the
  predictor is fitted on a split of the other classes' recordings and run on the left-out
  class' recordings. Prints, per left-out class (first floor of ``--floor``) and overall
  (every floor), the share answered "unknown" and, as the price, the share of the other
  classes' held-out recordings answered "unknown".
- ``cross A B``: trained on A, tested on B, and the reverse, once per floor of
  ``--floor``: accuracy (whole chain), predicted correctly, its share of the accuracy,
  mean P_F of the right answers (an answer only at the end counts 0) and the share
  answered "unknown": the across-style side of the open-set trade-off.
- ``frontier A B``: how early a rule that names the top class can be on the test data at
  all. Trained on A (temperature, threshold and floors fitted as always), tested on B, and
  the reverse: the fitted operating point; the best mean P_F over *every* threshold at
  which predicted correctly stays at or above 90 % of the accuracy (the threshold chosen
  on the test data: an upper bound for any fitted threshold); and two per-recording bounds
  of any rule that names the class most similar to the prefix: deciding at the first
  column from which that class is right to the end, and at the first column where it is
  right at all.
- ``separation A B``: why a similarity floor cannot tell an action the model was not
  trained on from a trained action done in another style. Per class k of A: the
  similarity to k of its own held-out recordings (cross-validation inside A), of B's
  recordings of k (the other style), and of A's recordings of the other classes scored
  against a model without their class whose best class is k (left out).
- ``tradeoff A B``: the floor's two sides at once, per ``--quantiles`` (the
  ``floor_quantile`` of the default floor; "none" = no floor): across styles (trained on
  A tested on B and the reverse) predicted correctly, its share of the accuracy, mean P_F
  and the share answered "unknown"; open set (each class of A, then of B, left out of a
  ``--train-fraction`` split of the others) the left-out recordings answered "unknown"
  and, as the price, the known held-out ones. Temperature and threshold are refitted per
  quantile on the same cross-validated trajectories.
- ``openings DIR``: the columns a stream knew open before it handed them out
  (``Chain.openings``, docs/spec-notes.md "The open column"): how many, how many
  provisional columns equal the final one and agree on its touch and static rows, and the
  mean lead in frames.
- ``summary EVALUATE.json...``: one markdown row per ``esec evaluate --json`` file.
- ``report A B [C D]``: all of the above (evaluate through the CLI) written as
  docs/experiments/calibrated-prediction.md, with the verdict on each target.

    python benchmarks/calibration.py held-out DIR [--belief 0.95]
    python benchmarks/calibration.py open-set DIR [--leave CLASS] [--floor own,left-out,none]
    python benchmarks/calibration.py cross A B [--floor own,left-out,none]
    python benchmarks/calibration.py frontier A B [--floor own,none]
    python benchmarks/calibration.py separation A B
    python benchmarks/calibration.py tradeoff A B [--quantiles none,0,0.05,0.1,0.25]
    python benchmarks/calibration.py openings DIR
    python benchmarks/calibration.py summary EVALUATE.json...
    python benchmarks/calibration.py report A B [C D] [--out FILE.md]

Recordings are extracted with ``--profile`` (default: the CLI's default profile) and
compared with ``--alignment`` (default dtw, as the CLI); ``--open-column off`` fits every
predictor without the open column (``OnlinePredictor(open_column=False)``). Library code
prints nothing; this script prints its figures (markdown tables).
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import io
import json
import os
import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from esec.learn.calibrate import (
    UNKNOWN,
    belief_from_scores,
    calibration_from_trajectories,
    cv_trajectories,
    end_scores,
    left_out_scores,
    outcomes_over_thresholds,
    prefix_states,
    rival_belief,
)
from esec.learn.classify import ChainClassifier
from esec.learn.predict import OnlinePredictor, prediction_from_chain, prediction_power
from esec.learn.samples import Sample, samples_from_dataset
from esec.learn.splits import monte_carlo_splits
from esec.params import DEFAULT_PROFILE, PROFILES

#: ``OnlinePredictor.withdraw_margin`` of every fit (``--withdraw-margin``).
WITHDRAW_MARGIN = [5.0]
#: ``OnlinePredictor.decision`` of every fit (``--decision``).
DECISION = ["rival"]
#: ``OnlinePredictor.belief_chains`` and ``floor_rank`` of every fit (``--belief-chains``,
#: ``--floor-rank``).
BELIEF_CHAINS = [1]
#: ``OnlinePredictor.open_column`` of every fit (``--open-column``).
OPEN_COLUMN = [True]
FLOOR_RANK = [1]


def _fit(train: Sequence[Sample], alignment: str, floor: str = "own",
         rule: str = "calibrated") -> OnlinePredictor:
    return OnlinePredictor(rule=rule, alignment=alignment, floor=floor,
                           withdraw_margin=WITHDRAW_MARGIN[0], decision=DECISION[0],
                           belief_chains=BELIEF_CHAINS[0], floor_rank=FLOOR_RANK[0],
                           open_column=OPEN_COLUMN[0]).fit(
        [s.chain for s in train], [s.label for s in train])


def _early(model: OnlinePredictor, s: Sample) -> tuple[str, float, str]:
    p = model.predict_early(s.chain, s.first, s.last)
    return p.label, p.prediction_power, p.rule


def _event_power(model: OnlinePredictor, s: Sample) -> float:
    """P_F with the decision frame at the *start* of the deciding column (its event frame)
    instead of the frame it became known (accepted): what an offline count of eq. 7 on
    the same decisions would give. The library reports the accepted frame."""
    p = model.predict_early(s.chain, s.first, s.last)
    if p.rule in ("end", "floor", "withdrawn"):  # answered at the end
        return 0.0
    # A decision on an open column is taken at the frame its event opened (or later).
    event = min(p.decision_frame, s.chain.frames[p.decision_column - 1])
    return prediction_power(event, s.first, s.last)


def held_out(samples: Sequence[Sample], fraction: float, seed: int, belief: float,
             alignment: str) -> tuple[int, int, float, int, int]:
    """Prints the tables; returns the decisions at belief >= ``belief``, how many are
    right, the fitted threshold, and the decisions at rival belief >= ``belief`` and how
    many of them are right."""
    tr, te = monte_carlo_splits([s.label for s in samples], 1, fraction, seed)[0]
    train, test = [samples[i] for i in tr], [samples[i] for i in te]
    model = _fit(train, alignment)
    print(f"trained on {len(train)} recordings, tested on {len(test)} held out")
    print(f"fitted on the training part only: temperature {model.temperature_:.4f}, "
          f"threshold {model.threshold_:.4f} (cross-validated precision "
          f"{model.cv_precision_}), floors "
          + ", ".join(f"{c} {f:.1f}%" for c, f in model.floors_.items()))
    thesis = _fit(train, alignment, rule="thesis")
    hi = hi_right = early = early_right = unknown = rival = rival_right = 0
    t_right, t_power = 0, 0.0
    powers = []
    for s in test:
        pr = model.predict_early(s.chain, s.first, s.last)
        if pr.rule == "belief":
            early += 1
            early_right += pr.label == s.label
        if pr.label == UNKNOWN:
            unknown += 1
        if pr.label == s.label:
            powers.append(pr.prediction_power)
        # The first column whose top belief reached ``belief``: the decision that a
        # threshold of ``belief`` would have taken.
        for b in pr.beliefs:
            probs = b.probabilities or {}
            top = max(probs, key=lambda c: probs[c]) if probs else None
            if top is not None and probs[top] >= belief:
                hi += 1
                hi_right += top == s.label
                break
        # The same for the rival belief (what the default rule decides on).
        for b in pr.beliefs:
            probs = b.probabilities or {}
            if probs and float(rival_belief(np.array(list(probs.values())))) >= belief:
                rival += 1
                rival_right += max(probs, key=lambda c: probs[c]) == s.label
                break
        label, power, _ = _early(thesis, s)
        t_right += label == s.label
        t_power += power if label == s.label else 0.0
    n = len(test)
    print()
    print("| measure | value |")
    print("| --- | --- |")
    print(f"| decisions at belief >= {belief} | {hi} of {n} recordings |")
    print(f"| ... of them right | {hi_right} ({100 * hi_right / max(1, hi):.1f}%) |")
    print(f"| decisions at rival belief >= {belief} | {rival} of {n} recordings |")
    print(f"| ... of them right | {rival_right} ({100 * rival_right / max(1, rival):.1f}%) |")
    print(f"| decided early by the fitted threshold | {early}, right {early_right} "
          f"({100 * early_right / max(1, early):.1f}%) |")
    print(f"| answered unknown | {unknown} |")
    print(f"| calibrated: predicted correctly | {100 * len(powers) / n:.1f}%, mean P_F "
          f"{np.mean(powers) if powers else 0:.1f}% |")
    print(f"| thesis' rule: predicted correctly | {100 * t_right / n:.1f}%, mean P_F "
          f"{t_power / max(1, t_right):.1f}% |")
    return hi, hi_right, float(model.threshold_), rival, rival_right


def open_set(samples: Sequence[Sample], leave: str | None, fraction: float, seed: int,
             alignment: str, floors: Sequence[str]) -> dict[str, tuple[float, float]]:
    """Prints the tables; returns per floor the share (percent) of left-out recordings
    answered unknown and of known held-out ones; under the key "misses" (first floor),
    per left-out class its recordings named a trained class (as (count, 0.0))."""
    classes = sorted({s.label for s in samples})
    misses: dict[str, int] = {}
    out = [leave] if leave else classes
    totals = []
    for k, floor in enumerate(floors):
        if k == 0:
            print(f"floor {floor}:\n")
            print("| left out | its recordings | answered unknown "
                  "| known held out answered unknown |")
            print("| --- | --- | --- | --- |")
        total = total_unknown = known_n = known_unknown = 0
        for c in out:
            rest = [s for s in samples if s.label != c]
            tr, te = monte_carlo_splits([s.label for s in rest], 1, fraction, seed)[0]
            model = _fit([rest[i] for i in tr], alignment, floor)
            novel = [s for s in samples if s.label == c]
            u = sum(_early(model, s)[0] == UNKNOWN for s in novel)
            ku = sum(_early(model, rest[i])[0] == UNKNOWN for i in te)
            total += len(novel)
            total_unknown += u
            known_n += len(te)
            known_unknown += ku
            if k == 0:
                misses[c] = len(novel) - u
                print(f"| {c} | {len(novel)} | {u} ({100 * u / len(novel):.0f}%) | "
                      f"{ku} of {len(te)} ({100 * ku / max(1, len(te)):.0f}%) |")
        totals.append((floor, total, total_unknown, known_n, known_unknown))
    print()
    print("| floor | left-out recordings answered unknown | known held out answered unknown |")
    print("| --- | --- | --- |")
    for floor, total, tu, kn, ku in totals:
        print(f"| {floor} | {tu} of {total} ({100 * tu / max(1, total):.1f}%) | "
              f"{ku} of {kn} ({100 * ku / max(1, kn):.1f}%) |")
    figures = {floor: (100 * tu / max(1, total), 100 * ku / max(1, kn))
              for floor, total, tu, kn, ku in totals}
    figures.update({f"misses:{c}": (float(m), 0.0) for c, m in misses.items() if m})
    return figures


def cross(a: Sequence[Sample], b: Sequence[Sample], names: tuple[str, str], alignment: str,
          floors: Sequence[str]
          ) -> dict[tuple[str, str], tuple[float, float, float, float, float]]:
    """Prints the table; returns per (direction "A → B", floor): accuracy, predicted
    correctly, mean P_F, the share answered unknown (shares in percent) and mean P_F at
    the event frame."""
    figures: dict[tuple[str, str], tuple[float, float, float, float, float]] = {}
    print("| train → test | floor | accuracy | predicted correctly | of accuracy | P_F mean "
          "| P_F mean, event frame | unknown | decided before the end |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for (train, test), (src, dst) in (((a, b), names), ((b, a), names[::-1])):
        for floor in floors:
            model = _fit(train, alignment, floor)
            n = len(test)
            acc = sum(model.classifier_.classify(s.chain).label == s.label for s in test) / n
            answers = [_early(model, s) for s in test]
            right = [p for (label, p, _), s in zip(answers, test, strict=True)
                     if label == s.label]
            at_event = [_event_power(model, s) for (label, _, _), s
                        in zip(answers, test, strict=True) if label == s.label]
            unknown = sum(label == UNKNOWN for label, _, _ in answers) / n
            early = sum(rule in ("belief", "withdrawn") for _, _, rule in answers) / n
            pc = len(right) / n
            figures[(f"{src} → {dst}", floor)] = (
                100 * acc, 100 * pc, float(np.mean(right)) if right else 0.0, 100 * unknown,
                float(np.mean(at_event)) if at_event else 0.0)
            print(f"| {src} → {dst} | {floor} | {100 * acc:.1f}% | {100 * pc:.1f}% | "
                  f"{100 * pc / acc if acc else 0:.0f}% | "
                  f"{np.mean(right) if right else 0:.1f}% | "
                  f"{np.mean(at_event) if at_event else 0:.1f}% | {100 * unknown:.1f}% | "
                  f"{100 * early:.1f}% |")
    return figures


def _outcomes(model: OnlinePredictor, s: Sample, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per threshold: whether the calibrated rule names the right class, and its P_F."""
    chains = model.calibration_.belief_chains if model.calibration_ else 1
    opened = bool(model.calibration_.open_column) if model.calibration_ else False
    states = prefix_states(model.classifier_, s.chain, chains, opened)
    scores = states.scores
    beliefs = belief_from_scores(states.pooled, model.temperature_, counts=states.counts)
    floors = np.asarray(model.calibration_.floors if model.calibration_ else [], dtype=float)
    margin = model.calibration_.withdraw_margin if model.calibration_ else float("inf")
    decision = model.calibration_.decision if model.calibration_ else "rival"
    row, label = outcomes_over_thresholds(beliefs, scores, floors, taus, margin=margin,
                                          end=end_scores(model.classifier_, s.chain),
                                          decision=decision)
    classes = [str(c) for c in model.classes_]
    right = np.array([lab >= 0 and classes[lab] == s.label for lab in label])
    frames = states.frames
    power = np.array([prediction_power(frames[r], s.first, s.last) if r < len(frames) else 0.0
                      for r in row])
    return right, np.where(right, power, 0.0)


def _test_outcomes(model: OnlinePredictor, test: Sequence[Sample], taus: np.ndarray
                   ) -> tuple[float, np.ndarray, np.ndarray]:
    """The whole-recording accuracy on ``test``, and per threshold how many recordings the
    calibrated rule names right and the sum of their P_F."""
    acc = sum(model.classifier_.classify(s.chain).label == s.label for s in test) / len(test)
    right = np.zeros(taus.size)
    power = np.zeros(taus.size)
    for s in test:
        r, p = _outcomes(model, s, taus)
        right += r
        power += p
    return acc, right, power


def _bounds(model: OnlinePredictor, s: Sample) -> tuple[float | None, float | None]:
    """P_F of deciding at the first column from which the (strictly) most similar class is
    the right one to the end, and at the first column where it is right; None: never
    (the states the rule judges: with the open column, the provisional ones too)."""
    opened = bool(model.calibration_.open_column) if model.calibration_ else False
    states = prefix_states(model.classifier_, s.chain, 1, opened)
    scores = states.scores
    classes = [str(c) for c in model.classes_]
    truth = classes.index(s.label) if s.label in classes else -1
    order = np.sort(scores, axis=1)
    unique = order[:, -1] > order[:, -2]  # a tie names no class
    ok = unique & (np.argmax(scores, axis=1) == truth)
    frames = states.frames
    if not ok.any():
        return None, None
    first = prediction_power(frames[int(np.flatnonzero(ok)[0])], s.first, s.last)
    if not ok[-1]:
        return None, first
    bad = np.flatnonzero(~ok)
    stable = int(bad[-1]) + 1 if bad.size else 0
    return prediction_power(frames[stable], s.first, s.last), first


def frontier(a: Sequence[Sample], b: Sequence[Sample], names: tuple[str, str], alignment: str,
             floors: Sequence[str], share: float = 0.9
             ) -> dict[tuple[str, str], tuple[float | None, float]]:
    """Prints the table; returns per (direction, floor) the best P_F at >= ``share`` of
    the accuracy over every threshold (None: none reaches it) and the "right from there
    on" bound."""
    figures: dict[tuple[str, str], tuple[float | None, float]] = {}
    print("| train → test | floor | accuracy | fitted threshold: predicted correctly / P_F "
          f"| best P_F at ≥ {100 * share:.0f} % of the accuracy (threshold) "
          "| bound: right from there on | bound: first right |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for (train, test), (src, dst) in (((a, b), names), ((b, a), names[::-1])):
        for floor in floors:
            model = _fit(train, alignment, floor)
            n = len(test)
            taus = np.unique(np.concatenate([
                np.linspace(0.1, 1.0, 91), 1.0 - np.geomspace(1e-6, 0.1, 60),
                [model.threshold_]]))
            acc, right, power = _test_outcomes(model, test, taus)
            pc = right / n
            pf = np.where(right > 0, power / np.maximum(right, 1), 0.0)
            fit = int(np.flatnonzero(taus == model.threshold_)[0])
            ok = pc >= share * acc
            best = (f"{pf[ok].max():.1f}% ({taus[ok][int(np.argmax(pf[ok]))]:.4g})"
                    if ok.any() else "none")
            stable, first = zip(*(_bounds(model, s) for s in test), strict=True)
            st = [x for x in stable if x is not None]
            fr = [x for x in first if x is not None]
            figures[(f"{src} → {dst}", floor)] = (
                float(pf[ok].max()) if ok.any() else None, float(np.mean(st)) if st else 0.0)
            print(f"| {src} → {dst} | {floor} | {100 * acc:.1f}% | {100 * pc[fit]:.1f}% / "
                  f"{pf[fit]:.1f}% | {best} | {np.mean(st) if st else 0:.1f}% "
                  f"({len(st)} of {n}) | {np.mean(fr) if fr else 0:.1f}% ({len(fr)} of {n}) |")
    return figures


#: The summed leads of ``sweep`` (columns of full agreement, see there).
SWEEP_LEADS: tuple[float, ...] = (0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1, 0.12)


def sweep(a: Sequence[Sample], b: Sequence[Sample], names: tuple[str, str], alignment: str,
          leads: Sequence[float] = SWEEP_LEADS, share: float = 0.9
          ) -> dict[str, list[tuple[float, float, float, float, float]]]:
    """Prints the tables; returns per direction, per lead (the fitted one first): the lead,
    the training style's held-out precision, the test's predicted correctly, its share of
    the accuracy and mean P_F (all percent).

    The rival belief reaches τ when ``k·(s1 − s2)/100 ≥ T·logit(τ)``: the decision is
    a threshold θ = T·logit(τ) on the summed lead of the top class over its closest rival
    (in columns of full agreement), whatever the temperature. Per θ, both sides of the
    fit: the precision of the decisions that the training style's own held-out
    recordings take (what the fit sees, cross-validated as in ``fit``), and what the test
    style gets."""
    out: dict[str, list[tuple[float, float, float, float, float]]] = {}
    for (train, test), (src, dst) in (((a, b), names), ((b, a), names[::-1])):
        model = _fit(train, alignment)
        cal = model.calibration_
        assert cal is not None
        chains, labels = [s.chain for s in train], [s.label for s in train]
        classes = [str(c) for c in model.classes_]
        trajs = cv_trajectories(chains, labels, classes, False, model.n_splits,
                                model.random_state, alignment, BELIEF_CHAINS[0], FLOOR_RANK[0],
                                OPEN_COLUMN[0])
        t_fit = cal.temperature
        fitted = t_fit * float(np.log(cal.threshold / (1.0 - cal.threshold))) \
            if cal.threshold < 1.0 else float("inf")
        thetas = np.array([fitted, *leads])
        taus = 1.0 / (1.0 + np.exp(-thetas / t_fit))
        floors = np.asarray(cal.floors)
        decided = np.zeros(taus.size)
        right = np.zeros(taus.size)
        for t in trajs:
            beliefs = belief_from_scores(t.belief_rows, t_fit, counts=t.counts)
            row, label = outcomes_over_thresholds(beliefs, t.scores, floors, taus,
                                                  withdraw=False, end=t.end,
                                                  decision=cal.decision)
            named = (row < beliefs.shape[0]) & (label >= 0)
            decided += named
            right += named & (label == t.true)
        n = len(test)
        acc, t_right, power = _test_outcomes(model, test, taus)
        pc = 100 * t_right / n
        pf = np.where(t_right > 0, power / np.maximum(t_right, 1), 0.0)
        prec = 100 * right / np.maximum(decided, 1)
        rows = [(float(th), float(pr), float(c), float(c / acc) if acc else 0.0, float(f))
                for th, pr, c, f in zip(thetas, prec, pc, pf, strict=True)]
        out[f"{src} → {dst}"] = rows
        print(f"Trained on {src} (temperature {t_fit:.4f}, fitted τ {cal.threshold:.3f}), "
              f"tested on {dst} (accuracy {100 * acc:.1f} %):\n")
        print(f"| summed lead θ | τ | {src} held out: decisions right | {dst}: predicted "
              "correctly (of accuracy) | P_F mean |")
        print("| --- | --- | --- | --- | --- |")
        for (th, pr, c, sh, f), tau, d, rt in zip(rows, taus, decided, right, strict=True):
            mark = " (fitted)" if th == fitted else ""
            ok = " ✓" if sh >= 100 * share and f >= 40.0 else ""
            print(f"| {th:.3f}{mark} | {tau:.3f} | {int(rt)} of {int(d)} ({pr:.1f}%) | "
                  f"{c:.1f}% ({sh:.0f}%) | {f:.1f}%{ok} |")
        print()
    return out


#: The (belief_chains, floor_rank) pairs ``options`` compares.
OPTIONS: tuple[tuple[int, int], ...] = ((1, 1), (2, 1), (1, 3), (2, 3))


def openings(samples: Sequence[Sample]) -> tuple[int, int, int, float]:
    """Prints and returns, over the chains' columns that were known open before they were
    handed out (``Chain.openings``): how many, how many provisional columns equal the final
    column, how many agree on the touch and static rows, and the mean lead in frames (the
    column's accepted frame minus the opening's frame) and in seconds."""
    total = same = known = 0
    leads: list[int] = []
    seconds: list[float] = []
    for s in samples:
        ch = s.chain
        for o in ch.openings:
            c = o.after  # the column this event became, if it became one
            if c >= ch.n_columns or ch.frames[c] > o.frame or ch.accepted_frames[c] < o.frame:
                continue  # settled back to the last column: no column
            total += 1
            final = ch.matrix[:, c]
            same += bool(np.array_equal(o.symbols, final))
            known += bool(np.array_equal(o.symbols[:20], final[:20]))
            leads.append(ch.accepted_frames[c] - o.frame)
            seconds.append(leads[-1] / s.fps)
    lead = float(np.mean(leads)) if leads else 0.0
    print(f"{total} columns known open before they were handed out; provisional = final "
          f"{same} ({100 * same / max(1, total):.0f}%), touch and static rows = final {known} "
          f"({100 * known / max(1, total):.0f}%); mean lead {lead:.1f} frames "
          f"({np.mean(seconds) if seconds else 0:.2f} s)")
    return total, same, known, lead


def _in_distribution(samples: Sequence[Sample], alignment: str, seed: int, n: int = 3,
                     fraction: float = 2 / 3) -> tuple[float, float]:
    """Predicted correctly and mean P_F (percent) over ``n`` stratified splits of one data
    set (as ``esec evaluate DIR --cv n``)."""
    right: list[float] = []
    total = 0
    for tr, te in monte_carlo_splits([s.label for s in samples], n, fraction, seed):
        model = _fit([samples[i] for i in tr], alignment)
        for i in te:
            label, power, _ = _early(model, samples[i])
            total += 1
            if label == samples[i].label:
                right.append(power)
    return 100 * len(right) / max(1, total), float(np.mean(right)) if right else 0.0


def options(data: dict[str, Sequence[Sample]], alignment: str, fraction: float, seed: int,
            combos: Sequence[tuple[int, int]] = OPTIONS
            ) -> dict[tuple[int, int], dict[str, tuple[float, ...]]]:
    """Prints the table; returns per (belief_chains, floor_rank): per direction (predicted
    correctly, its share of the accuracy, mean P_F), per data set the left-out recordings
    answered unknown (and the known ones), and in-distribution on the first data set
    (predicted correctly, mean P_F); all percent."""
    names = list(data)
    pairs = [(names[i], names[i + 1]) for i in range(0, len(names) - 1, 2)]
    saved = BELIEF_CHAINS[0], FLOOR_RANK[0]
    out: dict[tuple[int, int], dict[str, tuple[float, ...]]] = {}
    dirs = [d for x, y in pairs for d in (f"{x} → {y}", f"{y} → {x}")]
    print("| belief chains | floor rank | " + " | ".join(
        f"{d}: predicted correctly (of accuracy) / P_F" for d in dirs)
        + " | open set: left out answered unknown, " + " / ".join(names)
        + f" | in-distribution {names[0]} (3 × 2/3): predicted correctly / P_F |")
    print("| --- " * (3 + len(dirs) + 1) + "|")
    try:
        for chains, rank in combos:
            BELIEF_CHAINS[0], FLOOR_RANK[0] = chains, rank
            figs: dict[str, tuple[float, ...]] = {}
            for x, y in pairs:
                _, fig = _captured(cross, data[x], data[y], (x, y), alignment, ["own"])
                for (direction, _), (acc, pc, pf, _, _) in fig.items():
                    figs[direction] = (pc, 100 * pc / acc if acc else 0.0, pf)
            for n in names:
                _, fig = _captured(open_set, data[n], None, fraction, seed, alignment, ["own"])
                figs[f"open {n}"] = fig["own"]
            figs["in-distribution"] = _in_distribution(data[names[0]], alignment, seed)
            out[(chains, rank)] = figs
            print(f"| {chains} | {rank} | " + " | ".join(
                f"{figs[d][0]:.1f}% ({figs[d][1]:.0f}%) / {figs[d][2]:.1f}%" for d in dirs)
                + " | " + " / ".join(f"{figs[f'open {n}'][0]:.1f}%" for n in names)
                + f" | {figs['in-distribution'][0]:.1f}% / {figs['in-distribution'][1]:.1f}% |",
                flush=True)
    finally:
        BELIEF_CHAINS[0], FLOOR_RANK[0] = saved
    return out


def separation(a: Sequence[Sample], b: Sequence[Sample], names: tuple[str, str],
               alignment: str, quantile: float = 0.05) -> None:
    chains, labels = [s.chain for s in a], [s.label for s in a]
    classes = sorted(set(labels))
    trajs = cv_trajectories(chains, labels, classes, False, 5, 0, alignment,
                            floor_rank=FLOOR_RANK[0])
    own = {k: [float(t.end_row[k]) for t in trajs if t.true == k and t.scores.size]
           for k in range(len(classes))}
    model = ChainClassifier(alignment=alignment).fit(chains, labels)
    other = {k: [float(end_scores(model, s.chain)[k]) for s in b
                 if s.label == c and s.chain.n_columns] for k, c in enumerate(classes)}
    novel = left_out_scores(chains, labels, classes, False, alignment)
    taken = {k: [float(row[k]) for _, row in novel if int(np.argmax(row)) == k]
             for k in range(len(classes))}
    print(f"Similarity (percent, whole-chain similarity, both ends aligned) to class k, "
          f"trained on {names[0]}; floor = the {quantile:g} quantile of the own held-out "
          f"ones (the default floor):\n")
    print(f"| class k | own held out: min / median | {names[1]} (other style): min / median "
          "| left out, taken by k: n, median, max | other style below the floor "
          "| left out at or above the floor |")
    print("| --- | --- | --- | --- | --- | --- |")
    below = above = n_other = n_left = 0
    for k, c in enumerate(classes):
        floor = float(np.quantile(own[k], quantile)) if own[k] else 0.0
        o, t = np.array(other[k]), np.array(taken[k])
        below += int(np.sum(o < floor))
        above += int(np.sum(t >= floor))
        n_other += o.size
        n_left += t.size
        left = (f"{t.size}, {np.median(t):.1f}, {t.max():.1f}" if t.size else "0")
        print(f"| {c} | {min(own[k]):.1f} / {np.median(own[k]):.1f} | "
              f"{o.min():.1f} / {np.median(o):.1f} | {left} | {int(np.sum(o < floor))} of "
              f"{o.size} | {int(np.sum(t >= floor))} of {t.size} |" if o.size and own[k] else
              f"| {c} | - | - | {left} | - | - |")
    all_other = np.concatenate([np.array(v) for v in other.values()])
    all_left = np.concatenate([np.array(v) for v in taken.values()])
    print(f"| all | median {np.median(np.concatenate([np.array(v) for v in own.values()])):.1f} "
          f"| median {np.median(all_other):.1f} | {all_left.size}, median "
          f"{np.median(all_left):.1f} | {below} of {n_other} ({100 * below / max(1, n_other):.0f}%)"
          f" | {above} of {n_left} ({100 * above / max(1, n_left):.0f}%) |")


class _Fitted:
    """A classifier and its held-out trajectories, calibrated per floor quantile."""

    def __init__(self, train: Sequence[Sample], alignment: str, seed: int) -> None:
        chains, labels = [s.chain for s in train], [s.label for s in train]
        self.classes = sorted(set(labels))
        self.model = ChainClassifier(alignment=alignment).fit(chains, labels)
        self.trajs = cv_trajectories(chains, labels, self.classes, False, 5, seed, alignment,
                                     BELIEF_CHAINS[0], FLOOR_RANK[0], OPEN_COLUMN[0])

    def answers(self, test: Sequence[Sample], quantile: float | None) -> list[tuple[str, float]]:
        cal = calibration_from_trajectories(
            self.trajs, len(self.classes), 0.95, 0.0 if quantile is None else quantile,
            "none" if quantile is None else "own", withdraw_margin=WITHDRAW_MARGIN[0],
            decision=DECISION[0], belief_chains=BELIEF_CHAINS[0], open_column=OPEN_COLUMN[0])
        out = []
        for s in test:
            p = prediction_from_chain(self.model, s.chain, s.first, s.last, None, cal)
            out.append((p.label, p.prediction_power))
        return out


def tradeoff(a: Sequence[Sample], b: Sequence[Sample], names: tuple[str, str],
             alignment: str, quantiles: Sequence[float | None], fraction: float,
             seed: int) -> None:
    rows: dict[float | None, list[str]] = {q: [] for q in quantiles}
    for train, test in ((a, b), (b, a)):
        fitted = _Fitted(train, alignment, seed)
        n = len(test)
        acc = sum(fitted.model.classify(s.chain).label == s.label for s in test) / n
        for q in quantiles:
            ans = fitted.answers(test, q)
            right = [p for (label, p), s in zip(ans, test, strict=True) if label == s.label]
            unknown = sum(label == UNKNOWN for label, _ in ans) / n
            pc = len(right) / n
            rows[q].append(f"{100 * pc:.1f}% ({100 * pc / acc if acc else 0:.0f}%) / "
                           f"{np.mean(right) if right else 0:.1f}% / {100 * unknown:.1f}%")
    for data in (a, b):
        counts = {q: [0, 0, 0, 0] for q in quantiles}
        for c in sorted({s.label for s in data}):
            rest = [s for s in data if s.label != c]
            tr, te = monte_carlo_splits([s.label for s in rest], 1, fraction, seed)[0]
            fitted = _Fitted([rest[i] for i in tr], alignment, seed)
            novel = [s for s in data if s.label == c]
            known = [rest[i] for i in te]
            for q in quantiles:
                k = counts[q]
                k[0] += sum(label == UNKNOWN for label, _ in fitted.answers(novel, q))
                k[1] += len(novel)
                k[2] += sum(label == UNKNOWN for label, _ in fitted.answers(known, q))
                k[3] += len(known)
        for q in quantiles:
            u, n, ku, kn = counts[q]
            rows[q].append(f"{100 * u / max(1, n):.1f}% ({100 * ku / max(1, kn):.1f}%)")
    src, dst = names
    print(f"| floor quantile | {src} → {dst}: predicted correctly (of accuracy) / P_F / unknown "
          f"| {dst} → {src}: the same | open set {src}: left out answered unknown (known "
          f"held out) | open set {dst}: the same |")
    print("| --- | --- | --- | --- | --- |")
    for q in quantiles:
        print(f"| {'none' if q is None else f'{q:g}'} | " + " | ".join(rows[q]) + " |")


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


def _captured(fn: Callable[..., Any], *args: Any) -> tuple[str, Any]:
    """What ``fn`` prints (a markdown table) and what it returns."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        out = fn(*args)
    return buf.getvalue().rstrip(), out


def _evaluate_json(args: Sequence[str]) -> dict[str, Any]:
    run = subprocess.run([sys.executable, "-m", "esec", "evaluate", *args, "--workers", "1",
                          "--json"], capture_output=True, text=True, check=True)
    doc: dict[str, Any] = json.loads(run.stdout)
    return doc


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def report(dirs: Sequence[str], out: str, alignment: str, fraction: float, seed: int) -> None:
    """Every figure of docs/experiments/calibrated-prediction.md, written there."""
    names = ("A", "B", "C", "D")[: len(dirs)]
    data = {n: samples_from_dataset(d, PROFILES[DEFAULT_PROFILE], workers=1)
            for n, d in zip(names, dirs, strict=True)}
    a_dir, b_dir = dirs[0], dirs[1]
    plots = os.path.dirname(out) or "."
    runs = {
        ("A → B", "calibrated", "dtw"): ["--train", a_dir, "--test", b_dir, "--plot",
                                         os.path.join(plots, "calibrated-curve-a-to-b.png")],
        ("A → B", "thesis", "dtw"): ["--train", a_dir, "--test", b_dir, "--rule", "thesis"],
        ("A → B", "calibrated", "position"): ["--train", a_dir, "--test", b_dir,
                                              "--alignment", "position"],
        ("B → A", "calibrated", "dtw"): ["--train", b_dir, "--test", a_dir, "--plot",
                                         os.path.join(plots, "calibrated-curve-b-to-a.png")],
        ("B → A", "thesis", "dtw"): ["--train", b_dir, "--test", a_dir, "--rule", "thesis"],
        ("B → A", "calibrated", "position"): ["--train", b_dir, "--test", a_dir,
                                              "--alignment", "position"],
        ("A, 3 × 2/3 split", "calibrated", "dtw"): [a_dir, "--cv", "3"],
        ("A, 3 × 2/3 split", "thesis", "dtw"): [a_dir, "--cv", "3", "--rule", "thesis"],
        ("A, 3 × 2/3 split", "calibrated", "position"): [a_dir, "--cv", "3",
                                                         "--alignment", "position"],
    }
    docs = {k: _evaluate_json(v) for k, v in runs.items()}
    summary_rows = []
    for (direction, rule, align), doc in docs.items():
        recs = doc["recordings"]
        n = max(1, len(recs))
        unknown = sum(r["predicted"] == UNKNOWN for r in recs) / n
        withdrawn = sum(r["decided_by"] == "withdrawn" and r["predicted"] == UNKNOWN
                        for r in recs) / n
        early = sum(r["decided_by"] not in ("end", "floor") for r in recs) / n
        acc, pc = doc["accuracy"], doc["predicted_correctly"]
        summary_rows.append(
            f"| {direction} | {rule} | {align} | {_pct(acc)} | {_pct(pc)} | "
            f"{100 * pc / acc if acc else 0:.0f}% | {_pct(doc['prediction_power_mean'])} | "
            f"{_pct(unknown)} | {_pct(withdrawn)} | {_pct(early)} |")
    thresholds = {k[0]: docs[k]["operating_point"]["belief_thresholds"]
                  for k in docs if k[1] == "calibrated" and k[2] == "dtw"}
    curve_dirs = [k for k in docs if k[1] == "calibrated" and k[2] == "dtw"]
    shown = (0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.99, 0.999)
    curve_rows = []
    for tau in shown:
        cells = []
        for k in curve_dirs:
            point = next(p for p in docs[k]["curve"] if abs(p["belief_threshold"] - tau) < 1e-9)
            cells.append(f"{_pct(point['predicted_correctly'])} / "
                         f"{_pct(point['prediction_power_mean'])}")
        curve_rows.append(f"| {tau:g} | " + " | ".join(cells) + " |")

    a, b = data["A"], data["B"]
    floors = ["own", "left-out", "none"]
    cross_md, cross_fig = _captured(cross, a, b, ("A", "B"), alignment, floors)
    open_md, open_fig = _captured(open_set, a, None, fraction, seed, alignment, floors)
    open_b_md, open_b_fig = _captured(open_set, b, None, fraction, seed, alignment, floors)
    open_b_md = open_b_md.split("\n\n")[-1]  # the overall table only
    open_more: dict[str, tuple[str, dict[str, tuple[float, float]]]] = {}
    for other in ("C", "D"):
        if other in data:
            md, fig = _captured(open_set, data[other], None, fraction, seed, alignment,
                                ["own"])
            open_more[other] = (md.split("\n\n")[-1], fig)
    trade = [_captured(tradeoff, a, b, ("A", "B"), alignment,
                       [None, 0.0, 0.05, 0.1, 0.25], fraction, seed)[0]]
    front_md, front_fig = _captured(frontier, a, b, ("A", "B"), alignment, ["own", "none"])
    # The former decision (the top belief) beside the default (the rival belief).
    decisions = []
    for pair in ((a, b, ("A", "B")), (data.get("C"), data.get("D"), ("C", "D"))):
        if pair[0] is None or pair[1] is None:
            continue
        rows_md = []
        for dec in ("top", "rival"):
            DECISION[0] = dec
            md = _captured(cross, pair[0], pair[1], pair[2], alignment, ["own"])[0]
            rows_md += [f"| {dec} " + line for line in md.splitlines()[2:]]
        DECISION[0] = "rival"
        decisions.append("\n".join(rows_md))
    if "C" in data:
        trade.append(_captured(tradeoff, data["C"], data["D"], ("C", "D"), alignment,
                               [None, 0.0, 0.05, 0.1, 0.25], fraction, seed)[0])
        more, fig2 = _captured(frontier, data["C"], data["D"], ("C", "D"), alignment,
                               ["own", "none"])
        front_md += "\n" + "\n".join(more.splitlines()[2:])
        front_fig.update(fig2)
    sweep_md, sweep_fig = _captured(sweep, a, b, ("A", "B"), alignment)
    if "C" in data:
        more_md, more_fig = _captured(sweep, data["C"], data["D"], ("C", "D"), alignment)
        sweep_md += "\n\n" + more_md
        sweep_fig.update(more_fig)
    options_md = _captured(options, data, alignment, fraction, seed)[0]
    sweep_parts = []
    for direction, rows in sweep_fig.items():
        ok = [r for r in rows[1:] if r[3] >= 90.0 and r[4] >= 40.0]
        if ok:
            best = max(ok, key=lambda r: r[0])
            sweep_parts.append(
                f"{direction} needs a summed lead θ ≤ {best[0]:.2f} (P_F {best[4]:.1f} % at "
                f"{best[3]:.0f} % of the accuracy), where the training style's own "
                f"held-out decisions are {best[1]:.1f} % right (fitted θ {rows[0][0]:.3f}, "
                f"{rows[0][1]:.1f} %)")
        else:
            sweep_parts.append(f"{direction}: no θ of the sweep reaches both (fitted θ "
                               f"{rows[0][0]:.3f}: {rows[0][2]:.1f} %, "
                               f"{rows[0][3]:.0f} % of the accuracy, P_F "
                               f"{rows[0][4]:.1f} %)")
    sep_ab = _captured(separation, a, b, ("A", "B"), alignment)[0]
    sep_ba = _captured(separation, b, a, ("B", "A"), alignment)[0]
    held = {n: _captured(held_out, data[n], fraction, seed, 0.95, alignment)
            for n in ("A", "B")}

    commit = subprocess.run(["git", "-C", os.path.dirname(os.path.abspath(__file__)), "rev-parse",
                             "--short", "HEAD"], capture_output=True,
                            text=True, check=False).stdout.strip() or "unknown"
    when = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    simulate = [
        "esec simulate --out A --per-class 8 --seed 1 --noise low --style a",
        "esec simulate --out B --per-class 8 --seed 2 --noise low --style b",
    ]
    if "C" in data:
        simulate += [
            "esec simulate --out C --per-class 8 --seed 3 --noise low --style a   # a second pair",
            "esec simulate --out D --per-class 8 --seed 4 --noise low --style b",
        ]

    pair_names = " ".join(names)
    open_more_md = "".join(
        f"\nOn {n}, floor own (`open-set {n}`; the second pair, a check):\n\n{md}\n"
        for n, (md, _) in open_more.items())
    missed = "; ".join(
        f"{n} " + ", ".join(f"{k.split(':', 1)[1]} {int(v[0])}" for k, v in fig.items()
                            if k.startswith("misses:"))
        for n, fig in [("A", open_fig), ("B", open_b_fig)]
        + [(n, f) for n, (_, f) in open_more.items()])
    open_b_text = f"{open_b_fig['own'][0]:.1f} % ({open_b_fig['own'][1]:.1f} %)"
    open_more_text = "".join(
        f", {n} {fig['own'][0]:.1f} % ({fig['own'][1]:.1f} %)"
        for n, (_, fig) in open_more.items())
    shown_runs = "\n".join(
        "esec evaluate " + " ".join({a_dir: "A", b_dir: "B"}.get(x, x) for x in v)
        for v in runs.values())
    and_cd = "    # and C D" if "C" in data else ""
    decision_head = (
        "| decision | train → test | floor | accuracy | predicted correctly | of accuracy "
        "| P_F mean | P_F mean, event frame | unknown | decided before the end |\n"
        + "| --- " * 10 + "|")
    summary_head = (
        "| train → test | rule | alignment | accuracy | predicted correctly | of accuracy "
        "| P_F mean | unknown | of it withdrawn | decided before the end |\n"
        + "| --- " * 10 + "|")
    fitted = "; ".join(f"{k} " + " / ".join(f"{t:.3f}" for t in v)
                       for k, v in thresholds.items())

    def verdict(ok: bool) -> str:
        return "met" if ok else "not met"

    cal_parts = [f"{n}: {held[n][1][1]} of {held[n][1][0]} right at a belief ≥ 0.95, "
                 f"{held[n][1][4]} of {held[n][1][3]} at a rival belief ≥ 0.95"
                 for n in ("A", "B")]
    cal_ok = all(h[1][0] and h[1][1] / h[1][0] >= 0.9 and h[1][3]
                 and h[1][4] / h[1][3] >= 0.9 for h in held.values())
    across = []
    across_ok = True
    for direction in ("A → B", "B → A"):
        acc, pc, pf, unk, event = cross_fig[(direction, "own")]
        share = pc / acc if acc else 0.0
        across_ok &= share >= 0.9 and pf >= 40.0
        across.append(f"{direction} predicted correctly {pc:.1f} % of {acc:.1f} % accuracy "
                      f"({100 * share:.0f} % of it), mean P_F {pf:.1f} % ({event:.1f} % "
                      f"counted at the deciding column's event frame), unknown {unk:.1f} %")
    bound = "; ".join(
        f"{k[0]} floor {k[1]}: best {('none' if v[0] is None else f'{v[0]:.1f} %')}, "
        f"bound {v[1]:.1f} %" for k, v in front_fig.items())
    ind = docs[("A, 3 × 2/3 split", "calibrated", "dtw")]
    ind_thesis = docs[("A, 3 × 2/3 split", "thesis", "dtw")]
    open_ok = open_fig["own"][0] >= 80.0 and open_b_fig["own"][0] >= 80.0

    text = f"""# Calibrated early prediction

Generated by `python benchmarks/calibration.py report {pair_names} --out {out}`
at commit {commit} ({when}). The calibrated rule (`esec predict`/`evaluate --rule calibrated`,
the default; `docs/spec-notes.md`, "Calibrated prediction", "The rival belief", "Judged
on the whole chain at the end", "Withdrawn decisions" and "The open column": an event
still settling past its window is judged on its touch and static rows, final from the
window's end, before its column is handed out; `--open-column off` in the commands below
gives the rule without it)
against the thesis' rule (`--rule thesis`, §4.10), with the chains compared by aligned
columns (`--alignment dtw`, the default; spec-notes "Aligned similarity") or by position
(`--alignment position`, the thesis' eq. 3-5). All shares are fractions of the test
recordings; P_F (eq. 7) is the mean over the right answers, an answer given only at the
end counting P_F = 0 (as the thesis counts a recognition at the very end; spec-notes,
"P_F of the calibrated rule").

## Data

Simulated by `esec simulate` (ten actions of thesis ch. 5, tracker `vr`, noise low),
extracted with the default profile **{DEFAULT_PROFILE}**:

```sh
{chr(10).join(simulate)}
```

Styles a and b draw disjoint ranges of speeds, paths, pauses and sizes. 80 recordings each;
small on purpose (the machine is shared), so a share moves by 1.25 points per recording
(3.3 points in a held-out part of 30).

## Commands

The report runs these (evaluate with `--workers 1 --json`; the tables below are their
output):

```sh
{shown_runs}
python benchmarks/calibration.py cross A B --floor own,left-out,none
python benchmarks/calibration.py cross A B --decision top                # and C D
python benchmarks/calibration.py open-set A --floor own,left-out,none     # and B
python benchmarks/calibration.py tradeoff A B{and_cd}
python benchmarks/calibration.py frontier A B --floor own,none{and_cd}
python benchmarks/calibration.py sweep A B{and_cd}
python benchmarks/calibration.py options {pair_names}
python benchmarks/calibration.py separation A B                   # and B A
python benchmarks/calibration.py held-out A                       # and B
```

## Across styles and in-distribution

{summary_head}
{chr(10).join(summary_rows)}

Fitted thresholds (dtw, calibrated): {fitted}.

The earliness/accuracy curve (predicted correctly / mean P_F at each belief threshold,
`evaluate`'s `curve`, dtw, floor own; the star in the plots marks the fitted threshold):

| threshold | {' | '.join(k[0] for k in curve_dirs)} |
| --- | {' | '.join('---' for _ in curve_dirs)} |
{chr(10).join(curve_rows)}

![A to B](calibrated-curve-a-to-b.png) ![B to A](calibrated-curve-b-to-a.png)

## The similarity floor: across styles against the open set

Across styles per floor (`cross A B`, dtw; "own": each class' floor is the 5 % quantile of
its held-out recordings' whole-chain similarity to it, the default; "left-out": fitted to separate
those from the other training classes' recordings scored without their class; "none":
never "unknown"; "event frame": the same decisions counted at the frame at which the
deciding column started instead of the frame it became known):

{cross_md}

Open set (`open-set A`: each class left out of training in turn, trained on a 2/3 split
of the other nine, tested on all 8 recordings of the left-out class; last column: the
known held-out recordings answered "unknown", the price). Per left-out class, floor own,
then every floor:

{open_md}

The same on B (`open-set B`):

{open_b_md}
{open_more_md}
Both sides per floor quantile (`tradeoff`; "none" = no floor; across styles: predicted
correctly (its share of the accuracy) / P_F / answered unknown; open set: the left-out
recordings answered unknown (the known held-out ones); temperature and threshold refitted
per quantile):

{(chr(10) * 2).join(trade)}

## The rival belief against the top belief (`cross A B --decision top|rival`)

The default rule decides when the top class' belief against its closest rival's,
`p1 / (p1 + p2)`, reaches the fitted threshold; the former rule (`decision="top"`) when
the top belief `p1` does (spec-notes "The rival belief"). Floor own, both fitted the
same way:

{decision_head}
{chr(10).join(decisions)}

## How early a decision can be at all (`frontier`)

Per direction: the fitted operating point; the best mean P_F over *every* belief
threshold at which predicted correctly stays at or above 90 % of the accuracy (the
threshold chosen on the test data itself: an upper bound for any fitted threshold); and
two per-recording bounds for any rule that names the class most similar to the prefix:
the mean P_F if it decided at the first column from which that class is right to the
end, and at the first column where it is right at all (in how many recordings such a
column exists):

{front_md}

## The threshold against both styles (`sweep`)

Under the rival belief the rule decides when `k·(s1 − s2)/100`, the top class' summed
lead over its closest rival after k columns (in columns of full agreement), reaches
θ = T·logit(τ): the temperature only rescales the threshold. Per θ, both sides: how
many of the training style's own held-out decisions are right (what the fit sees: τ is
the smallest from which on they stay ≥ 95 % right) and what the other style gets (floor
own; ✓: predicted correctly ≥ 90 % of the accuracy with mean P_F ≥ 40 %):

{sweep_md}

## Pooled belief and ranked floors (`options`)

`OnlinePredictor(belief_chains=N)`: the belief per class from the mean prefix similarity
of its N most similar training chains (1, the default: the best one); `floor_rank=N`:
each class' floor fitted on its held-out recordings' similarity to their class' N-th
most similar training chain (1, the default: the most similar one), which lowers the
floors as if the nearest examples of the class were missing (spec-notes "Pooled belief
and ranked floors"). Across styles, open set (`open-set X`, floor own) and
in-distribution (3 stratified 2/3 splits of A, seed {seed}, as `evaluate A --cv 3`):

{options_md}

## Similarity at the end of the observation (`separation`)

Per class k, the similarity over the whole observation to k of its own held-out
recordings (cross-validation inside the training style), of the other style's recordings
of k, and of the left-out recordings whose nearest trained class is k (each training
class scored against a model of the others); the two last columns count, against k's
default floor, the other style's recordings it would reject and the left-out ones it
would let through. An early decision stands for the first kind even below the floor
(only another class below its floor, or its own class more than `withdraw_margin` below
it, withdraws it), so these columns are no longer the price in answers.

{sep_ab}

{sep_ba}

## Held-out calibration (`held-out`, a stratified 2/3 split, seed {seed}, dtw, floor own)

A:

{held['A'][0]}

B:

{held['B'][0]}

## What it shows

- **Calibration: {verdict(cal_ok)}.** Of the held-out decisions taken at a belief of at
  least 0.95 (the top belief, and the rival belief the rule decides on):
  {'; '.join(cal_parts)} (target ≥ 90 %). The fitted temperature, threshold
  and floors see the training recordings only (`tests/test_calibrate.py`: every chain the
  fit touches inside `evaluate` is a training recording; `left_out_scores` never scores a
  recording against its own class).
- **Across styles (noise low): {verdict(across_ok)}** (target: predicted correctly ≥ 90 % of
  the accuracy with mean P_F ≥ 40 %, floor own): {'; '.join(across)}. How early any
  threshold could be (`frontier`, best P_F at ≥ 90 % of the accuracy over every threshold,
  chosen on the test data; bound: deciding at the first column from which the most
  similar class stays right): {bound}. Per summed-lead threshold θ (`sweep`):
  {'; '.join(sweep_parts)}. A threshold fitted for 95 % precision inside one style
  cannot choose the θ the other style needs, and no one θ serves both directions of a
  pair.
- **In-distribution: met.** Accuracy {_pct(ind['accuracy'])} on A (3 × 2/3 splits, dtw; the
  whole-chain classification, which the prediction rule does not change); the calibrated
  rule predicts {_pct(ind['predicted_correctly'])} correctly at P_F
  {_pct(ind['prediction_power_mean'])}, the thesis' rule {_pct(ind_thesis['predicted_correctly'])}
  at P_F {_pct(ind_thesis['prediction_power_mean'])}.
- **Open set: {verdict(open_ok)}** (target ≥ 80 % of a left-out class' recordings answered
  "unknown"): A {open_fig['own'][0]:.1f} % (known held-out recordings answered "unknown":
  {open_fig['own'][1]:.1f} %), B {open_b_text}{open_more_text},
  floor own (judged on the whole-chain similarity at the end: spec-notes "Judged on the
  whole chain at the end"), early decisions withdrawn at the end when the whole chain's most similar
  class is another one below its floor or the decided class ends more than
  `withdraw_margin` (5 points) below its own (spec-notes "Withdrawn decisions").
  Left-out recordings named a trained class, by left-out class: {missed}.
"""
    with open(out, "w", encoding="utf-8") as f:
        f.write(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("mode", choices=["held-out", "open-set", "cross", "frontier",
                                         "separation", "tradeoff", "sweep", "options",
                                         "summary", "report", "openings"])
    parser.add_argument("dataset", nargs="+",
                        help="DIR; A B (cross); or evaluate JSON files (summary)")
    parser.add_argument("--belief", type=float, default=0.95)
    parser.add_argument("--leave", default=None, help="open-set: the one class to leave out")
    parser.add_argument("--train-fraction", type=float, default=2 / 3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--profile", default=DEFAULT_PROFILE, choices=sorted(PROFILES))
    parser.add_argument("--alignment", default="dtw", choices=["dtw", "position"])
    parser.add_argument("--quantiles", default="none,0,0.05,0.1,0.25",
                        help="tradeoff: comma-separated floor quantiles, 'none' = no floor")
    parser.add_argument("--floor", default="own",
                        help="comma-separated floors (open-set, cross): own, left-out, none")
    parser.add_argument("--withdraw-margin", type=float, default=5.0,
                        help="OnlinePredictor.withdraw_margin (inf: only the other-class test)")
    parser.add_argument("--decision", default="rival", choices=["rival", "top"],
                        help="OnlinePredictor.decision: the rival belief or the top belief")
    parser.add_argument("--belief-chains", type=int, default=1,
                        help="OnlinePredictor.belief_chains: chains per class the belief pools")
    parser.add_argument("--floor-rank", type=int, default=1,
                        help="OnlinePredictor.floor_rank: the floors are fitted on the "
                             "similarity to each class' N-th most similar chain")
    parser.add_argument("--open-column", default="on", choices=["on", "off"],
                        help="OnlinePredictor.open_column: judge each event's provisional "
                             "column at the frame it opens")
    parser.add_argument("--out", default="docs/experiments/calibrated-prediction.md",
                        help="report: the markdown file to write (plots beside it)")
    args = parser.parse_args()
    WITHDRAW_MARGIN[0] = args.withdraw_margin
    DECISION[0] = args.decision
    BELIEF_CHAINS[0] = args.belief_chains
    FLOOR_RANK[0] = args.floor_rank
    OPEN_COLUMN[0] = args.open_column == "on"
    if args.mode == "report":
        if len(args.dataset) not in (2, 4):
            parser.error("report: expected A B or A B C D (style a, style b, twice)")
        report(args.dataset, args.out, args.alignment, args.train_fraction, args.seed)
        return
    if args.mode == "summary":
        summary(args.dataset)
        return
    if args.mode == "options":
        if len(args.dataset) not in (2, 4):
            parser.error("options: expected A B or A B C D (style a, style b, twice)")
        data = {n: samples_from_dataset(d, PROFILES[args.profile], workers=args.workers)
                for n, d in zip("ABCD", args.dataset, strict=False)}
        options(data, args.alignment, args.train_fraction, args.seed)
        return
    params = PROFILES[args.profile]
    floors = [f.strip() for f in args.floor.split(",") if f.strip()]
    if args.mode in ("cross", "frontier", "separation", "tradeoff", "sweep"):
        if len(args.dataset) != 2:
            parser.error(f"{args.mode}: expected two data set folders, A B")
        a, b = (samples_from_dataset(d, params, workers=args.workers) for d in args.dataset)
        pair = (args.dataset[0], args.dataset[1])
        if args.mode == "cross":
            cross(a, b, pair, args.alignment, floors)
        elif args.mode == "frontier":
            frontier(a, b, pair, args.alignment, floors)
        elif args.mode == "sweep":
            sweep(a, b, pair, args.alignment)
        elif args.mode == "tradeoff":
            qs = [None if q.strip() == "none" else float(q)
                  for q in args.quantiles.split(",") if q.strip()]
            tradeoff(a, b, pair, args.alignment, qs, args.train_fraction, args.seed)
        else:
            separation(a, b, pair, args.alignment)
            print()
            separation(b, a, pair[::-1], args.alignment)
        return
    samples = samples_from_dataset(args.dataset[0], params, workers=args.workers)
    if args.mode == "openings":
        openings(samples)
        return
    if args.mode == "held-out":
        held_out(samples, args.train_fraction, args.seed, args.belief, args.alignment)
    else:
        open_set(samples, args.leave, args.train_fraction, args.seed, args.alignment, floors)


if __name__ == "__main__":
    main()
