"""ESEC and SEC recognition of recordings (thesis §4.9, §4.10), optionally after grammar
denoising (``greedy``: thesis §4.6; ``viterbi``), as a scikit-learn estimator on samples."""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted

from esec.chain import Chain
from esec.compare import check_alignment
from esec.denoise import CausalDenoiser, check_denoiser, denoise_chain
from esec.errors import ParameterError
from esec.grammar import Grammar, learned_grammar
from esec.learn.classify import (
    ChainClassifier,
    Classification,
    Labels,
    checked_labels,
    scores_from_similarities,
)
from esec.learn.predict import OnlinePredictor, Prediction, check_rule
from esec.learn.recogniser import labels_of
from esec.learn.samples import Sample, query_from_recording, sample_from_recording
from esec.params import Params, default_params
from esec.recording import Recording

__all__ = ["ChainMethod", "denoised_stream", "library_grammar"]


@functools.cache
def library_grammar() -> Grammar:
    """The grammar of Appendix A learned from the theoretical library (cached)."""
    from esec.library import library_chains

    return Grammar().fit(library_chains())


def denoised_stream(chain: Chain, denoiser: CausalDenoiser) -> Chain:
    """``chain`` corrected column by column as a stream would be (causal: no look-ahead);
    each corrected column keeps the frames of the observed column that produced it."""
    cols: list[npt.NDArray[np.int8]] = []
    frames: list[int] = []
    accepted: list[int] = []
    for c in range(chain.n_columns):
        out = denoiser.push(chain.matrix[:, c])
        if out is not None:
            cols.append(out)
            frames.append(chain.frames[c])
            accepted.append(chain.accepted_frames[c])
    if not cols:
        return chain
    return Chain(np.stack(cols, axis=1), tuple(frames), tuple(accepted), chain.roles, chain.name,
                 static_rows=chain.static_rows)


class ChainMethod(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """ESEC (or, with ``sec``, SEC) nearest-chain classification and online prediction of
    recordings, optionally after grammar denoising (``denoise``: none, greedy, viterbi);
    ``params`` carries the prediction rule's thresholds.

    Training chains are denoised offline. A test chain is denoised offline for whole-chain
    classification and causally (column by column) for prediction, so that prediction never
    sees the future. A whole recording is classified on both readings, the denoised and
    the observed chain, their similarities averaged (``Params.denoise_observed_weight``;
    spec-notes "Denoising", "Both readings"); where the classes still tie, the observed
    chains break the tie ("Ties after denoising"): denoising never decides what it made
    indistinguishable.

    ``rule`` and ``target_precision`` choose the prediction rule
    (:class:`~esec.learn.predict.OnlinePredictor`): the calibrated belief (default) or the
    thesis' rule; ``alignment`` how prefixes and chains are compared: ``dtw`` (default,
    columns aligned by dynamic time warping) or ``position`` (the thesis' eq. 3-5).

    Learned: ``predictor_`` (:class:`OnlinePredictor`), ``classifier_`` (its
    :class:`ChainClassifier`), ``classes_``; with a denoiser, ``grammar_``: the grammar
    learned from the training chains with the library's as prior
    (:func:`esec.grammar.learned_grammar`), and ``observed_classifier_``: a
    :class:`ChainClassifier` of the training chains as observed (not denoised), the
    observed reading. The grammar uses no label, and never a test chain.
    """

    def __init__(
        self, sec: bool = False, denoise: str = "none", params: Params | None = None,
        rule: str = "calibrated", target_precision: float = 0.95, alignment: str = "dtw",
    ) -> None:
        self.sec = sec
        self.alignment = alignment
        self.denoise = denoise
        self.params = params
        self.rule = rule
        self.target_precision = target_precision

    @property
    def name(self) -> str:
        return ("sec" if self.sec else "esec") + (
            "" if self.denoise == "none" else f"+{self.denoise}"
        )

    def _params(self) -> Params:
        return self.params if self.params is not None else default_params()

    def _offline(self, sample: Sample, training: bool = False) -> Chain:
        """``sample``'s chain denoised offline; ``training``: it is one of the chains the
        grammar was learned from (its own columns do not count as other recordings')."""
        if self.denoise == "none":
            return sample.chain
        p = self._params()
        return denoise_chain(
            sample.chain, self.grammar_, self.denoise,  # type: ignore[arg-type]
            p.denoise_cell_error, sample.n_frames, p.denoise_event_weight, p.denoise_margin,
            fps=sample.fps, event_seconds=p.denoise_event_seconds,
            vocabulary_ratio=p.denoise_vocabulary_ratio, dropout_units=p.denoise_dropout_units,
            keep_seen=p.denoise_keep_seen, in_grammar=training,
        ).chain

    def causal_denoiser(self) -> CausalDenoiser | None:
        """A fresh causal denoiser of this fitted method (None without denoising)."""
        if self.denoise == "none":
            return None
        check_is_fitted(self)
        p = self._params()
        return CausalDenoiser(
            self.grammar_, self.denoise,  # type: ignore[arg-type]
            p.denoise_cell_error, p.denoise_event_weight, p.denoise_margin,
            keep_seen=p.denoise_keep_seen,
        )

    def _query(self, x: Sample | Recording) -> Sample:
        """``x`` as a sample to recognise: a Recording is extracted (with ``params``)."""
        if isinstance(x, Sample):
            return x
        if isinstance(x, Recording):
            return query_from_recording(x, self.params)
        raise ParameterError(f"expected a Sample or a Recording, got {type(x).__name__}")

    def fit(self, X: Sequence[Sample | Recording], y: Sequence[str] | None = None
            ) -> ChainMethod:
        """Fit on the training samples ``X`` (:class:`Sample`, or labelled
        :class:`~esec.recording.Recording` objects, extracted here with ``params``);
        ``y`` their labels (default: each sample's own). Returns ``self``."""
        check_denoiser(self.denoise)
        check_rule(self.rule)
        check_alignment(self.alignment)
        # Without y a recording's own label is its training label (an error without one).
        samples = [sample_from_recording(x, self.params)
                   if isinstance(x, Recording) and y is None else self._query(x) for x in X]
        labels = checked_labels(len(samples), labels_of(samples, y), "recording")
        if self.denoise != "none":
            self.grammar_: Grammar = learned_grammar(
                [s.chain for s in samples], library_grammar(), self._params().grammar_prior_weight
            )
            self.observed_classifier_ = ChainClassifier(
                sec=self.sec, alignment=self.alignment).fit([s.chain for s in samples], labels)
        self.predictor_ = OnlinePredictor(
            sec=self.sec, params=self.params, rule=self.rule,
            target_precision=self.target_precision, alignment=self.alignment,
            floor_quantile=self._params().floor_quantile,
            floor=self._params().similarity_floor,
        ).fit(
            [self._offline(s, training=True) for s in samples], labels
        )
        self.classifier_: ChainClassifier = self.predictor_.classifier_
        self.classes_: Labels = self.predictor_.classes_
        return self

    def classification(self, sample: Sample | Recording) -> Classification:
        """Label, best similarity and per-class scores of the whole chain (of a
        :class:`Sample` or a :class:`~esec.recording.Recording`, labelled or not): without
        denoising, of the observed chain; with it, of both readings, the similarities of
        the denoised chain to the denoised training chains and of the observed chain to the
        observed ones averaged with ``Params.denoise_observed_weight`` (spec-notes
        "Denoising", "Both readings"); ties broken by the observed chains."""
        check_is_fitted(self)
        sample = self._query(sample)
        if self.denoise == "none":
            return self.classifier_.classify(sample.chain)
        w = self._params().denoise_observed_weight
        classes = [str(c) for c in self.classifier_.classes_]
        codes = self.classifier_.label_codes_
        observed = self.observed_classifier_.similarities(sample.chain)
        sims = (self.classifier_.similarities(self._offline(sample)) + w * observed) / (1.0 + w)
        b, best, _ = scores_from_similarities(sims, codes, classes)
        tied = [b, *(k for k in range(len(classes)) if best[k] == best[b] and k != b)]
        if len(tied) > 1:
            # The observed chains decide among the tied classes: their best similarity,
            # then their mean; of equal keys the first (the combined order).
            _, o_best, o_mean = scores_from_similarities(observed, codes, classes)
            b = max(tied, key=lambda k: (o_best[k], o_mean[k]))
        in_class = np.flatnonzero(codes == b)
        nearest = int(in_class[np.argmax(sims[in_class])])
        return Classification(classes[b], float(best[b]),
                              {c: float(v) for c, v in zip(classes, best, strict=True)}, nearest)

    def predict(self, X: Sequence[Sample | Recording]) -> Labels:
        """The whole-recording label of every sample (or recording)."""
        return np.array([self.classification(s).label for s in X], dtype=np.str_)

    def predict_early(self, sample: Sample | Recording) -> Prediction:
        """The online prediction over the causally denoised stream of columns (of a
        :class:`Sample` or a :class:`~esec.recording.Recording`, labelled or not)."""
        check_is_fitted(self)
        sample = self._query(sample)
        chain = sample.chain
        denoiser = self.causal_denoiser()
        if denoiser is not None:
            chain = denoised_stream(chain, denoiser)
        return self.predictor_.predict_early(chain, sample.first, sample.last)
