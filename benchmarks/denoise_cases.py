"""Where denoising moves single recordings, against the noise-free twins: the cases behind
the figures of ``docs/experiments/grammar-denoising.md``.

For paired datasets (``--clean DIR --noisy DIR``, the same relative paths: ``esec simulate``
with the same seed and ``--noise none`` / ``low`` / ``high``), with the default profile and
the grammar of ``esec noise`` (each recording denoised by the grammar learned from the noisy
chains of the other four folds, recording i in fold i mod 5), print:

- every recording whose denoised chain differs from its clean twin in other cell-frames than
  the noisy chain does (``esec noise``'s fixed / broken, per recording), with each changed
  column of the noisy chain (its frames, whether it is a false event, what it became: a
  column of the clean twin or not) and the cells changed;
- every tracker drop-out of the noisy chains (a pair (A, A, A) for at most
  ``Params.denoise_dropout_units`` between two sightings), per class, and how many of them
  have the same relations before and after (the ones the denoiser undoes);
- with ``--cv N`` (default 5; 0: off), the recordings of the ``esec evaluate --cv N`` splits
  (2/3 of each class trains, seed 0) that the ESEC without denoising gets wrong on the noisy
  chains but right on the clean twins, with their false events and the clean events they
  miss (what a denoiser would have to repair), and the recordings whose label the
  denoiser changes (ESEC, ``--denoise``), with the class scores of both readings.

A measurement with the labels and the clean twins, as ``denoise_bounds.py``; no label or
clean chain reaches the denoiser. Usage::

    python benchmarks/denoise_cases.py --clean sim0/a/none --noisy sim0/a/low [--cv 5]
        [--denoise greedy]
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from esec.chain import N_PAIRS
from esec.denoise import _weights, denoise_chain
from esec.grammar import learned_grammar
from esec.learn.chain_method import ChainMethod, library_grammar
from esec.learn.classify import ChainClassifier
from esec.learn.noise import NOISE_FOLDS, frames_from_chain
from esec.learn.samples import Sample, samples_from_paths
from esec.learn.splits import monte_carlo_splits
from esec.params import default_params
from esec.recording.datasets import dataset_paths
from esec.symbols import Symbol

_A, _X, _U = int(Symbol.A), int(Symbol.X), int(Symbol.U)


def _short(name: str) -> str:
    return Path(name).stem


def _pairs(clean_root: Path, noisy_root: Path) -> tuple[list[Sample], list[Sample]]:
    p = default_params()
    cp = {q.relative_to(clean_root): q for q in dataset_paths(clean_root)}
    npaths = {q.relative_to(noisy_root): q for q in dataset_paths(noisy_root)}
    common = sorted(set(cp) & set(npaths))
    clean = samples_from_paths([cp[k] for k in common], clean_root, p, workers=1)
    noisy = samples_from_paths([npaths[k] for k in common], noisy_root, p, workers=1)
    return clean, noisy


def corrections(clean: list[Sample], noisy: list[Sample], method: str) -> list[str]:
    """Lines for every recording whose cell-frames denoising fixes or breaks."""
    p = default_params()
    k = min(NOISE_FOLDS, len(noisy))
    grammars = [learned_grammar([s.chain for i, s in enumerate(noisy) if i % k != f],
                                library_grammar(), p.grammar_prior_weight) for f in range(k)]
    lines = []
    for i, (x, c) in enumerate(zip(noisy, clean, strict=True)):
        n = min(x.n_frames, c.n_frames)
        den = denoise_chain(x.chain, grammars[i % k], method,  # type: ignore[arg-type]
                            p.denoise_cell_error, n, p.denoise_event_weight, p.denoise_margin,
                            fps=x.fps, event_seconds=p.denoise_event_seconds,
                            vocabulary_ratio=p.denoise_vocabulary_ratio,
                            dropout_units=p.denoise_dropout_units,
                            keep_seen=p.denoise_keep_seen)
        cf = frames_from_chain(c.chain, n)
        before = frames_from_chain(x.chain, n) != cf
        after = frames_from_chain(den.chain, n) != cf
        fixed = int(np.count_nonzero(before & ~after))
        broken = int(np.count_nonzero(~before & after))
        if not (fixed or broken):
            continue
        truth = {c.chain.matrix[:, j].tobytes() for j in range(c.chain.n_columns)}
        fixed_m = x.chain.matrix.copy()
        for corr in den.corrections:
            fixed_m[corr.row, corr.column] = int(corr.after)
        frames = [*x.chain.frames, n]
        lines.append(f"{x.label}/{_short(x.name)}: cell-frames fixed {fixed}, broken {broken}"
                     f" ({x.fps:g} fps)")
        for col in sorted({corr.column for corr in den.corrections}):
            cells = ", ".join(f"row {corr.row} {corr.before.name} -> {corr.after.name}"
                              for corr in den.corrections if corr.column == col)
            was = "false event" if x.chain.matrix[:, col].tobytes() not in truth else "true"
            now = "a clean column" if fixed_m[:, col].tobytes() in truth else "no clean column"
            lines.append(f"  column {col} (frames {frames[col]}-{frames[col + 1]}, {was}) -> "
                         f"{now}: {cells}")
    return lines


def dropouts(noisy: list[Sample]) -> list[str]:
    """Short A runs between two sightings per class: all, and with the same relations on
    both sides."""
    p = default_params()
    every: Counter[str] = Counter()
    same: Counter[str] = Counter()
    for s in noisy:
        m = s.chain.matrix.astype(np.intp)
        w = _weights(s.chain, s.n_frames, p.denoise_event_weight, s.fps,
                     p.denoise_event_seconds)
        for q in range(N_PAIRS):
            rows = [q, q + N_PAIRS, q + 2 * N_PAIRS]
            trip = m[rows]
            absent = np.all(trip == _A, axis=0)
            present = ~np.any(np.isin(trip, (_A, _X, _U)), axis=0)
            c = 1
            while c < m.shape[1]:
                if not (absent[c] and present[c - 1]):
                    c += 1
                    continue
                e = c
                while e < m.shape[1] and absent[e]:
                    e += 1
                if e < m.shape[1] and present[e] and float(w[c:e].sum()) <= \
                        p.denoise_dropout_units:
                    every[s.label] += 1
                    same[s.label] += int(np.array_equal(trip[:, c - 1], trip[:, e]))
                c = e
    return [f"{lab}: {every[lab]} pair drop-outs, {same[lab]} with the same relations before "
            f"and after" for lab in sorted({s.label for s in noisy}) if every[lab]]


def cv_cases(clean: list[Sample], noisy: list[Sample], cv: int, method: str) -> list[str]:
    """The cross-validated cases of the module docstring (ESEC)."""
    labels = [s.label for s in noisy]
    splits = monte_carlo_splits(labels, cv, 2 / 3, 0)
    lines = []
    p = default_params()
    for k, (tr, te) in enumerate(splits):
        plain_n = ChainClassifier().fit([noisy[i].chain for i in tr], [labels[i] for i in tr])
        plain_c = ChainClassifier().fit([clean[i].chain for i in tr], [labels[i] for i in tr])
        den = ChainMethod(denoise=method, params=p, rule="thesis").fit([noisy[i] for i in tr])
        for i in te:
            got_n = str(plain_n.predict([noisy[i].chain])[0])
            got_c = str(plain_c.predict([clean[i].chain])[0])
            got_d = den.classification(noisy[i]).label
            name = f"{labels[i]}/{_short(noisy[i].name)} (split {k})"
            if got_n != labels[i] and got_c == labels[i]:
                xm, cm = noisy[i].chain.matrix, clean[i].chain.matrix
                truth = {cm[:, j].tobytes() for j in range(cm.shape[1])}
                seen = {xm[:, j].tobytes() for j in range(xm.shape[1])}
                false = [j for j in range(xm.shape[1]) if xm[:, j].tobytes() not in truth]
                missed = [j for j in range(cm.shape[1]) if cm[:, j].tobytes() not in seen]
                lines.append(f"noisy wrong, clean twin right: {name} -> {got_n}; columns noisy "
                             f"{xm.shape[1]}, clean {cm.shape[1]}; false events at {false}; "
                             f"clean columns missed at {missed}")
            if got_d != got_n:
                obs = den.observed_classifier_.similarities(noisy[i].chain)
                dsim = den.classifier_.similarities(den._offline(noisy[i]))
                codes = den.classifier_.label_codes_
                cls = [str(c) for c in den.classifier_.classes_]
                pick = sorted({got_n, got_d})
                score = ", ".join(
                    f"{c}: observed {float(obs[codes == cls.index(c)].max()):.3f}, denoised "
                    f"{float(dsim[codes == cls.index(c)].max()):.3f}" for c in pick)
                lines.append(f"denoising changes the label: {name} {got_n} -> {got_d} ({score})")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clean", required=True)
    ap.add_argument("--noisy", required=True)
    ap.add_argument("--cv", type=int, default=5)
    ap.add_argument("--denoise", default="greedy", choices=("greedy", "viterbi"))
    a = ap.parse_args()
    clean, noisy = _pairs(Path(a.clean), Path(a.noisy))
    print(f"{len(noisy)} recording pairs, {a.noisy} against {a.clean}, {a.denoise}")
    print("recordings whose cell-frames denoising changes (esec noise's folds):")
    for line in corrections(clean, noisy, a.denoise):
        print("  " + line)
    units = default_params().denoise_dropout_units
    print(f"tracker drop-outs of the noisy chains (pairs; at most {units:g} units):")
    for line in dropouts(noisy):
        print("  " + line)
    if a.cv > 0:
        print(f"cross-validated cases (--cv {a.cv}, ESEC):")
        for line in cv_cases(clean, noisy, a.cv, a.denoise):
            print("  " + line)


if __name__ == "__main__":
    main()
