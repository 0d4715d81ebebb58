"""Detection and correction rates of grammar denoising where the clean chain is known
(thesis §5.1, Table 2: 749 false events, 52.75% detected, 64.12% of those corrected, FPR 0).

The thesis compares extracted chains with the ideal ones and counts *false events*. esec
does the same against the chain of the same scene without noise: a column of the noisy
chain is a false event when no column of the clean chain holds the same 30 symbols. The
denoiser decides per event (:mod:`esec.denoise`): a false event is *detected* when the
denoiser rejects it (the grammar says it is noise) and *corrected* when the column it
becomes equals a column of the clean chain. A *false alarm* is a true event (a column the
clean chain has) that the denoiser rejects: the thesis' FPR. ``flagged`` counts the cells
the rule-based detector flags (rule types 2 and 3), for comparison. Event-level counting ignores
when, within the recording, an event happens; the frame-level comparison (how many
cell-frames differ from the clean chain before and after denoising) is reported beside it
(``docs/spec-notes.md``, "Noise rates").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt

from esec.chain import Chain
from esec.denoise import DenoiseMethod, denoise_chain, detect_cells
from esec.errors import ChainError
from esec.grammar import Grammar, learned_grammar
from esec.learn.samples import Sample
from esec.params import Params, default_params

__all__ = [
    "NoiseRates", "frames_from_chain", "noise_rates", "rates_by_class", "total_rates",
]


def frames_from_chain(chain: Chain, n_frames: int) -> npt.NDArray[np.int8]:
    """(rows, n_frames): the value of every row at every frame (a column holds from its
    start frame to the start of the next)."""
    if chain.n_columns == 0:
        raise ChainError(f"chain {chain.name!r}: has no columns")
    starts = np.asarray(chain.frames)
    idx = np.searchsorted(starts, np.arange(n_frames), side="right") - 1
    idx = np.clip(idx, 0, chain.n_columns - 1)
    return chain.matrix[:, idx]


@dataclass(frozen=True)
class NoiseRates:
    events: int  # columns of the noisy chains
    false_events: int
    detected: int
    corrected: int  # among the detected false events
    false_alarms: int  # true events the denoiser rejects
    flagged: int  # cells the rule-based detector flags
    wrong_frames_before: int  # cell-frames that differ from the clean chain
    wrong_frames_after: int  # ... after denoising
    one_frame: int = 0  # false events that last one frame
    one_cell: int = 0  # false events one cell away from a column of the clean chain
    frames_fixed: int = 0  # cell-frames unlike the clean chain that denoising made like it
    frames_broken: int = 0  # cell-frames like the clean chain that denoising made unlike it

    @property
    def detection_rate(self) -> float | None:
        return self.detected / self.false_events if self.false_events else None

    @property
    def correction_rate(self) -> float | None:
        return self.corrected / self.detected if self.detected else None

    def to_dict(self) -> dict[str, float | int | None]:
        return {
            "events": self.events, "false_events": self.false_events,
            "detected": self.detected, "corrected": self.corrected,
            "false_alarms": self.false_alarms, "flagged": self.flagged,
            "wrong_frames_before": self.wrong_frames_before,
            "wrong_frames_after": self.wrong_frames_after,
            "one_frame": self.one_frame, "one_cell": self.one_cell,
            "frames_fixed": self.frames_fixed, "frames_broken": self.frames_broken,
            "detection_rate": self.detection_rate, "correction_rate": self.correction_rate,
        }


def noise_rates(
    noisy: Chain, clean: Chain, n_frames: int, grammar: Grammar, method: DenoiseMethod,
    cell_error: float = 0.05, event_weight: float = 4.0, margin: float = 0.0,
    fps: float | None = None, event_seconds: float = 0.5,
    vocabulary_ratio: float = 0.0, dropout_units: float = 0.0, keep_seen: int = 0,
) -> NoiseRates:
    """False events of ``noisy`` against ``clean`` and what ``method`` detects and corrects
    (``grammar``: learned without ``clean``, e.g. from the noisy chains and the library)."""
    true_columns = {clean.matrix[:, c].tobytes() for c in range(clean.n_columns)}
    den = denoise_chain(noisy, grammar, method, cell_error, n_frames, event_weight, margin,
                        fps=fps, event_seconds=event_seconds,
                        vocabulary_ratio=vocabulary_ratio, dropout_units=dropout_units,
                        keep_seen=keep_seen)
    fixed = noisy.matrix.copy()  # the corrected columns, aligned with the noisy ones
    for corr in den.corrections:
        fixed[corr.row, corr.column] = int(corr.after)
    cells = detect_cells(noisy, grammar)
    rejected = {int(corr.column) for corr in den.corrections}
    false_events = detected = corrected = false_alarms = one_frame = one_cell = 0
    starts = np.asarray(noisy.frames)
    durations = np.diff(np.append(starts, max(n_frames, int(starts[-1]) + 1)))
    for c in range(noisy.n_columns):
        is_true = noisy.matrix[:, c].tobytes() in true_columns
        if is_true:
            false_alarms += c in rejected
            continue
        false_events += 1
        one_frame += int(durations[c] <= 1)
        one_cell += int(np.min(np.count_nonzero(clean.matrix != noisy.matrix[:, c:c + 1],
                                                axis=0)) == 1)
        if c in rejected:
            detected += 1
            corrected += fixed[:, c].tobytes() in true_columns
    cf = frames_from_chain(clean, n_frames)
    wrong_before = frames_from_chain(noisy, n_frames) != cf
    wrong_after = frames_from_chain(den.chain, n_frames) != cf
    return NoiseRates(noisy.n_columns, false_events, detected, corrected, false_alarms,
                      len(cells), int(np.count_nonzero(wrong_before)),
                      int(np.count_nonzero(wrong_after)), one_frame, one_cell,
                      int(np.count_nonzero(wrong_before & ~wrong_after)),
                      int(np.count_nonzero(~wrong_before & wrong_after)))


def total_rates(rates: Sequence[NoiseRates]) -> NoiseRates:
    """The rates pooled over many recordings (counts added)."""
    return NoiseRates(*(sum(getattr(r, f) for r in rates) for f in (
        "events", "false_events", "detected", "corrected", "false_alarms", "flagged",
        "wrong_frames_before", "wrong_frames_after", "one_frame", "one_cell",
        "frames_fixed", "frames_broken")))


#: Folds of :func:`rates_by_class`: each recording is denoised by the grammar of the others.
NOISE_FOLDS: Final = 5


def rates_by_class(
    noisy: Sequence[Sample], clean: Sequence[Sample], method: DenoiseMethod,
    prior: Grammar, params: Params | None = None, folds: int = NOISE_FOLDS,
) -> dict[str, NoiseRates]:
    """Rates of ``method`` per class over paired samples (``noisy[i]`` is the scene of
    ``clean[i]`` with noise). Recording ``i`` falls in fold ``i % folds`` and is denoised
    by the grammar learned from the noisy chains of the other folds with ``prior`` (the
    library's) as prior: no label, no clean chain and not the chain itself goes into it, as
    in cross-validation where it is learned from the training fold (the event vocabulary
    would otherwise count every observed column at least once). ``folds=1``: one grammar
    of all noisy chains."""
    p = params if params is not None else default_params()
    if folds < 1:
        raise ChainError(f"noise rates: expected at least one fold, got {folds}")
    k = min(folds, len(noisy))
    grammars = []
    for f in range(k):
        train = [s.chain for i, s in enumerate(noisy) if k == 1 or i % k != f]
        grammars.append(learned_grammar(train, prior, p.grammar_prior_weight))
    out: dict[str, list[NoiseRates]] = {}
    for i, (n, c) in enumerate(zip(noisy, clean, strict=True)):
        out.setdefault(n.label, []).append(noise_rates(
            n.chain, c.chain, min(n.n_frames, c.n_frames), grammars[i % k], method,
            p.denoise_cell_error, p.denoise_event_weight, p.denoise_margin,
            fps=n.fps, event_seconds=p.denoise_event_seconds,
            vocabulary_ratio=p.denoise_vocabulary_ratio,
            dropout_units=p.denoise_dropout_units, keep_seen=p.denoise_keep_seen))
    return {k: total_rates(v) for k, v in sorted(out.items())}
