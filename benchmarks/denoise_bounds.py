"""How far event-level correction could go at best, against the noise-free twins.

For paired datasets (``--clean DIR --noisy DIR``, the same relative paths: ``esec
simulate`` with the same seed and ``--noise none`` / ``low`` / ``high``), with the default
profile, print:

- the cell-frames that differ from the clean chains as extracted (and how many of them lie
  in true columns: timing, a true event starting earlier or later), and if every false event
  (a noisy column that no column of the clean chain holds) were replaced by (a) the column
  before it (the event rejected) or (b) the clean column nearest to it in cells (an oracle
  that knows the clean chain): what rejecting and replacing whole columns could gain;
- the clean columns the noisy chain misses (no noisy column holds them): events a
  correction would have to insert;
- with ``--cv N`` (default 5; 0: off), cross-validated accuracy (the splits of ``esec
  evaluate --cv N``: 2/3 of each class trains, seed 0; nearest chain, ``dtw``), ESEC and
  SEC, of: the chains as extracted; the clean twins (train and test: a perfect
  denoiser); the oracle of above (every false event -> the nearest clean column) on train
  and test chains, and on the test chains only (training chains as extracted); the clean
  twin of the test chain against training chains as extracted. This shows what an
  event-level correction could win in accuracy at best;
- the precision of a class-conditional event vocabulary that knows the test recording's
  class: a column that at most ``--rare`` of the same class' other noisy chains (out of
  fold, recording i in fold i mod 5) contain is replaced by a column one cell away that at
  least ``--frequent`` of them contain; counted are false events fixed (become a clean
  column), true events changed and false events changed into other false events.

No label reaches the library's denoiser; this is a measurement with the labels and the clean
twins, to show what evidence the chains hold (``docs/spec-notes.md``, "Denoising"). Usage:
``python benchmarks/denoise_bounds.py --clean sim/a/none --noisy sim/a/low [--rare 0.1]
[--frequent 0.7] [--cv 5] [--json]``; ``--json`` prints the same figures as one JSON object
(counts under ``counts``, accuracies under ``accuracy`` as ``[esec, sec]`` in %).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np
import numpy.typing as npt

from esec.chain import Chain, dedupe_columns
from esec.learn.classify import ChainClassifier
from esec.learn.noise import frames_from_chain
from esec.learn.samples import Sample, samples_from_paths
from esec.learn.splits import monte_carlo_splits
from esec.params import default_params
from esec.recording.datasets import dataset_paths
from esec.symbols import Symbol

_U = int(Symbol.U)
_FOLDS = 5
_ORDER = (
    "false events", "cell-frames as extracted", "of those, inside true columns",
    "cell-frames, false events rejected",
    "cell-frames, false events -> nearest clean column", "clean events missed",
    "cell-frames, class-conditional vocabulary", "vocabulary: false events fixed",
    "vocabulary: true events changed",
    "vocabulary: false events changed to other false events",
)


def _columns(m: npt.NDArray[np.int8]) -> set[bytes]:
    return {m[:, j].tobytes() for j in range(m.shape[1])}


def _replaced(noisy: Sample, out: npt.NDArray[np.int8]) -> Chain:
    keep = dedupe_columns(out)
    ch = noisy.chain
    return Chain(out[:, keep], tuple(ch.frames[k] for k in keep),
                 tuple(ch.accepted_frames[k] for k in keep), ch.roles, ch.name,
                 static_rows=ch.static_rows)


def _accuracy(train: list[Chain], test: list[Chain], labels: list[str],
              splits: list[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]],
              sec: bool) -> float:
    """Share (%) of test chains whose nearest training chain has their label."""
    right = total = 0
    for tr, te in splits:
        model = ChainClassifier(sec=sec).fit([train[i] for i in tr], [labels[i] for i in tr])
        got = model.predict([test[i] for i in te])
        right += sum(str(g) == labels[i] for g, i in zip(got, te, strict=True))
        total += len(te)
    return 100.0 * right / max(total, 1)


def _wrong(noisy: Sample, out: npt.NDArray[np.int8], clean: Sample) -> int:
    fixed = _replaced(noisy, out)
    n = min(noisy.n_frames, clean.n_frames)
    return int(np.count_nonzero(frames_from_chain(fixed, n) != frames_from_chain(clean.chain, n)))


def bounds(clean_root: Path, noisy_root: Path, rare: float = 0.1, frequent: float = 0.7,
           cv: int = 5) -> dict[str, object]:
    """The figures of the module docstring for one pair of data sets."""
    p = default_params()
    croot, nroot = clean_root, noisy_root
    cp = {q.relative_to(croot): q for q in dataset_paths(croot)}
    npaths = {q.relative_to(nroot): q for q in dataset_paths(nroot)}
    common = sorted(set(cp) & set(npaths))
    clean = samples_from_paths([cp[k] for k in common], croot, p, workers=1)
    noisy = samples_from_paths([npaths[k] for k in common], nroot, p, workers=1)
    tot: Counter[str] = Counter()
    oracle: list[Chain] = []
    for i, (c, x) in enumerate(zip(clean, noisy, strict=True)):
        cm, xm = c.chain.matrix, x.chain.matrix
        truth = _columns(cm)
        false = [j for j in range(xm.shape[1]) if xm[:, j].tobytes() not in truth]
        tot["false events"] += len(false)
        tot["cell-frames as extracted"] += _wrong(x, xm, c)
        n = min(x.n_frames, c.n_frames)
        starts = np.asarray(x.chain.frames)
        at = np.clip(np.searchsorted(starts, np.arange(n), side="right") - 1, 0, xm.shape[1] - 1)
        true_frame = ~np.isin(at, false)
        diff = frames_from_chain(x.chain, n) != frames_from_chain(c.chain, n)
        tot["of those, inside true columns"] += int(np.count_nonzero(diff[:, true_frame]))
        prev, near = xm.copy(), xm.copy()
        for j in false:
            if j:
                prev[:, j] = prev[:, j - 1]
            near[:, j] = cm[:, int(np.argmin(np.count_nonzero(cm != xm[:, j:j + 1], axis=0)))]
        tot["cell-frames, false events rejected"] += _wrong(x, prev, c)
        tot["cell-frames, false events -> nearest clean column"] += _wrong(x, near, c)
        oracle.append(_replaced(x, near))
        seen_noisy = _columns(xm)
        tot["clean events missed"] += sum(1 for b in truth if b not in seen_noisy)
        # class-conditional vocabulary (knows the class; out of fold)
        same = [o.chain.matrix for k, o in enumerate(noisy)
                if k % _FOLDS != i % _FOLDS and o.label == x.label]
        if not same:
            continue
        seen: Counter[bytes] = Counter()
        for mm in same:
            seen.update(_columns(mm))
        vocab = np.array([np.frombuffer(b, dtype=np.int8) for b in seen]).T
        share = np.array([seen[b] for b in seen], dtype=np.float64) / len(same)
        out = xm.copy()
        for j in range(xm.shape[1]):
            col = xm[:, j:j + 1]
            if seen.get(col.tobytes(), 0) / len(same) > rare:
                continue
            ok = ((np.count_nonzero(vocab != col, axis=0) == 1) & (share >= frequent)
                  & ~np.any((vocab == _U) & (col != _U), axis=0))
            if not ok.any():
                continue
            out[:, j] = vocab[:, np.flatnonzero(ok)[np.argmax(share[ok])]]
            if xm[:, j].tobytes() in truth:
                tot["vocabulary: true events changed"] += 1
            elif out[:, j].tobytes() in truth:
                tot["vocabulary: false events fixed"] += 1
            else:
                tot["vocabulary: false events changed to other false events"] += 1
        tot["cell-frames, class-conditional vocabulary"] += _wrong(x, out, c)
    accuracy: dict[str, list[float]] = {}
    if cv > 0:
        labels = [x.label for x in noisy]
        splits = [(np.asarray(tr), np.asarray(te))
                  for tr, te in monte_carlo_splits(labels, cv, 2 / 3, 0)]
        obs = [x.chain for x in noisy]
        twins = [c.chain for c in clean]
        rows = (("as extracted", obs, obs), ("clean twins", twins, twins),
                ("oracle, train and test", oracle, oracle),
                ("oracle, test chains only", obs, oracle),
                ("clean test chain, training as extracted", obs, twins))
        for name, train, test in rows:
            accuracy[name] = [_accuracy(train, test, labels, splits, sec)
                              for sec in (False, True)]
    return {"recordings": len(common), "rare": rare, "frequent": frequent, "cv": cv,
            "counts": {k: tot[k] for k in _ORDER}, "accuracy": accuracy}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clean", required=True)
    ap.add_argument("--noisy", required=True)
    ap.add_argument("--rare", type=float, default=0.1)
    ap.add_argument("--frequent", type=float, default=0.7)
    ap.add_argument("--cv", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    doc = bounds(Path(a.clean), Path(a.noisy), a.rare, a.frequent, a.cv)
    if a.json:
        print(json.dumps(doc, indent=1))
        return
    print(f"{doc['recordings']} recording pairs, {a.noisy} against {a.clean}; vocabulary: "
          f"rare <= {a.rare:g}, frequent >= {a.frequent:g}")
    counts: dict[str, int] = doc["counts"]  # type: ignore[assignment]
    for k in _ORDER:
        print(f"  {k}: {counts[k]}")
    acc: dict[str, list[float]] = doc["accuracy"]  # type: ignore[assignment]
    if acc:
        print(f"  accuracy, --cv {a.cv} (ESEC / SEC, %):")
        for name, (e, s_) in acc.items():
            print(f"    {name}: {e:.1f} / {s_:.1f}")

if __name__ == "__main__":
    main()
