"""How far event-level correction could go at best, against the noise-free twins.

For paired datasets (``--clean DIR --noisy DIR``, the same relative paths: ``esec
simulate`` with the same seed and ``--noise none`` / ``low`` / ``high``), with the default
profile, print:

- the cell-frames that differ from the clean chains as extracted (and how many of them lie
  in true columns: timing, a true event starting earlier or later), and if every false event
  (a noisy column that no column of the clean chain holds) were replaced by (a) the column
  before it (the event rejected) or (b) the clean column nearest to it in cells (an oracle
  that knows the clean chain): what rejecting and replacing whole columns could gain;
- the precision of a class-conditional event vocabulary that knows the test recording's
  class: a column that at most ``--rare`` of the same class' other noisy chains (out of
  fold, recording i in fold i mod 5) contain is replaced by a column one cell away that at
  least ``--frequent`` of them contain; counted are false events fixed (become a clean
  column), true events changed and false events changed into other false events.

No label reaches the library's denoiser; this is a measurement with the labels and the clean
twins, to show what evidence the chains hold (``docs/spec-notes.md``, "Denoising"). Usage:
``python benchmarks/denoise_bounds.py --clean sim/a/none --noisy sim/a/low [--rare 0.1]
[--frequent 0.7]``.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np
import numpy.typing as npt

from esec.chain import Chain, dedupe_columns
from esec.learn.noise import frames_from_chain
from esec.learn.samples import Sample, samples_from_paths
from esec.params import default_params
from esec.recording.datasets import dataset_paths
from esec.symbols import Symbol

_U = int(Symbol.U)
_FOLDS = 5
_ORDER = (
    "false events", "cell-frames as extracted", "of those, inside true columns",
    "cell-frames, false events rejected",
    "cell-frames, false events -> nearest clean column",
    "cell-frames, class-conditional vocabulary", "vocabulary: false events fixed",
    "vocabulary: true events changed",
    "vocabulary: false events changed to other false events",
)


def _columns(m: npt.NDArray[np.int8]) -> set[bytes]:
    return {m[:, j].tobytes() for j in range(m.shape[1])}


def _wrong(noisy: Sample, out: npt.NDArray[np.int8], clean: Sample) -> int:
    keep = dedupe_columns(out)
    ch = noisy.chain
    fixed = Chain(out[:, keep], tuple(ch.frames[k] for k in keep),
                  tuple(ch.accepted_frames[k] for k in keep), ch.roles, ch.name,
                  static_rows=ch.static_rows)
    n = min(noisy.n_frames, clean.n_frames)
    return int(np.count_nonzero(frames_from_chain(fixed, n) != frames_from_chain(clean.chain, n)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clean", required=True)
    ap.add_argument("--noisy", required=True)
    ap.add_argument("--rare", type=float, default=0.1)
    ap.add_argument("--frequent", type=float, default=0.7)
    a = ap.parse_args()
    p = default_params()
    croot, nroot = Path(a.clean), Path(a.noisy)
    cp = {q.relative_to(croot): q for q in dataset_paths(croot)}
    npaths = {q.relative_to(nroot): q for q in dataset_paths(nroot)}
    common = sorted(set(cp) & set(npaths))
    clean = samples_from_paths([cp[k] for k in common], croot, p, workers=1)
    noisy = samples_from_paths([npaths[k] for k in common], nroot, p, workers=1)
    tot: Counter[str] = Counter()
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
            if seen.get(col.tobytes(), 0) / len(same) > a.rare:
                continue
            ok = ((np.count_nonzero(vocab != col, axis=0) == 1) & (share >= a.frequent)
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
    print(f"{len(common)} recording pairs, {a.noisy} against {a.clean}; vocabulary: "
          f"rare <= {a.rare:g}, frequent >= {a.frequent:g}")
    for k in _ORDER:
        print(f"  {k}: {tot[k]}")


if __name__ == "__main__":
    main()
