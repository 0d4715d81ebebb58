"""Labelled samples: what recognition, prediction and the baselines need of one recording.

A :class:`Sample` carries the ESEC of a recording, the frames at which the hand enters and
leaves the scene (the action length L of thesis eq. 7) and the hand's trajectory (for the
object-free HMM baseline, thesis Appendix B). Extraction of a data set runs in worker
processes when asked to, since recordings are independent.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from esec.chain import Chain, extraction_from_recording, row_index
from esec.errors import DatasetError
from esec.fileio import Progress, ProgressCallback
from esec.geometry import canonical_boxes
from esec.params import Params, default_params
from esec.recording import Recording, dataset_paths, labelled_recording
from esec.symbols import Aspect, Symbol

__all__ = [
    "Sample",
    "hand_span_from_chain",
    "library_samples",
    "query_from_recording",
    "sample_from_recording",
    "samples_from_dataset",
    "samples_from_paths",
]

Floats = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Sample:
    """One labelled recording as the methods see it."""

    name: str
    label: str
    chain: Chain  # the raw extracted ESEC
    first: int  # frame at which the hand appears in the scene (eq. 7)
    last: int  # frame at which it leaves
    n_frames: int
    fps: float
    hand_track: Floats | None = None  # (F, 3) hand box centre, canonical frame, NaN = unseen
    meta: Mapping[str, Any] = field(default_factory=dict)


_HG_STATIC = row_index(Aspect.STATIC, ("H", "G"))
_OUT = (int(Symbol.O), int(Symbol.A), int(Symbol.U), int(Symbol.X))


def hand_span_from_chain(chain: Chain, n_frames: int) -> tuple[int, int]:
    """First and last frame of the hand "in the scene" (thesis §4.10, eq. 7): from the
    first column where the hand is a neighbour of the Ground (ssr:H,G neither O, A, U nor X)
    to the start of the column after the last such column (the end of the recording when
    the hand never leaves). Short drop-outs in between (a tracker losing the hand for a
    frame) do not end the action. ``docs/spec-notes.md``, "Action length".
    """
    if chain.sec or chain.n_columns == 0:
        return 0, max(0, n_frames - 1)
    row = chain.matrix[_HG_STATIC]
    idx = np.flatnonzero(~np.isin(row, _OUT))
    if idx.size == 0:
        return 0, max(0, n_frames - 1)
    first = chain.frames[int(idx[0])]
    after = int(idx[-1]) + 1
    last = chain.frames[after] if after < chain.n_columns else n_frames - 1
    return int(first), int(max(first, last))


def sample_from_recording(rec: Recording, params: Params | None = None) -> Sample:
    """Extract the ESEC and the hand trajectory of a labelled recording (to train on, or
    to test against its label). A recording to recognise needs no label:
    :func:`query_from_recording`."""
    if rec.label is None:
        raise DatasetError(
            f"{rec.source}: no label; training and evaluation need labelled recordings "
            "(to recognise an unlabelled one: query_from_recording, or pass the Recording "
            "to classification/predict/predict_early)"
        )
    return _sample(rec, rec.label, params)


def query_from_recording(rec: Recording, params: Params | None = None) -> Sample:
    """The sample of a recording to recognise (``classification``, ``predict``,
    ``predict_early``): labelled or not; its label, if any, is kept and never used. Its
    label is "" without one, so that ``fit`` refuses it as a training sample."""
    return _sample(rec, rec.label if rec.label is not None else "", params)


def _sample(rec: Recording, label: str, params: Params | None) -> Sample:
    ext = extraction_from_recording(rec, params)
    first, last = hand_span_from_chain(ext.chain, rec.n_frames)
    track: Floats | None = None
    hand = ext.roles.index("hand")
    if hand is not None:
        box = canonical_boxes(np.asarray(rec.boxes[:, hand], dtype=np.float64), rec.up)
        track = np.where(rec.visible[:, hand, None], (box[:, :3] + box[:, 3:]) / 2, np.nan)
    return Sample(rec.source, label, ext.chain, first, last, rec.n_frames, rec.fps, track)


def _sample_job(args: tuple[str, str, Params]) -> Sample:
    path, root, params = args
    return sample_from_recording(labelled_recording(path, root), params)


def samples_from_paths(
    paths: Sequence[Path], root: Path, params: Params | None = None, workers: int = 1,
    label: str = "", progress: ProgressCallback | None = None,
) -> list[Sample]:
    """Samples of the given recordings of data set ``root`` (in the given order);
    ``workers > 1`` extracts in that many processes. Progress goes to ``progress``
    (:mod:`esec.fileio` protocol), never to the terminal."""
    p = params if params is not None else default_params()
    jobs = [(str(path), str(root), p) for path in paths]
    bar = Progress(len(jobs), label or f"extracting {root}", progress)
    out: list[Sample] = []
    if workers <= 1 or len(jobs) < 4:
        for job in jobs:
            out.append(_sample_job(job))
            bar.advance()
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for sample in pool.map(_sample_job, jobs, chunksize=4):
                out.append(sample)
                bar.advance()
    return out


def samples_from_dataset(
    folder: str | Path, params: Params | None = None, workers: int | None = None,
    progress: ProgressCallback | None = None,
) -> list[Sample]:
    """Samples of every recording of a data set folder (sorted by path). ``workers``
    defaults to the number of cores."""
    root = Path(folder)
    paths = dataset_paths(root)
    n = workers if workers is not None else (os.cpu_count() or 1)
    return samples_from_paths(paths, root, params, n, progress=progress)


def library_samples(names: Sequence[str] | None = None) -> list[Sample]:
    """The theoretical library's ideal chains as training samples (one per action; the
    label is the action's name). Only their chains are used."""
    from esec.library import load_library

    actions = load_library()
    chosen = list(actions) if names is None else list(names)
    out = []
    for name in chosen:
        chain = actions[name].chain
        n = chain.n_columns
        out.append(Sample(f"library:{name}", name, chain, 0, max(0, n - 1), n, 1.0))
    return out
