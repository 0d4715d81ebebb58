"""The HMM hand-trajectory baseline (thesis App. B, §4.11, ch. 3 §IV-F; after [40, 46]).

One discrete left-right HMM per class and feature (orientation, velocity, location) is
trained by Baum–Welch (hmmlearn ``CategoricalHMM``), scored by the forward algorithm, and
the three per-feature decisions are fused by majority vote. Prediction follows App. B.0.1:
the class recognised on each growing prefix ending at a window of δ frames forms the
membership array, and the action counts as predicted at the start of the window from
which the recognition stays correct to the end (eq. 17).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Self

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted

from esec.baselines.trajectory import (
    N_ORIENTATIONS,
    HandPath,
    HandTrajectory,
    edges_from_values,
    local_from_path,
    location_from_path,
    orientation_from_path,
    path_from_trajectory,
    quantised_from_values,
    trajectory_from_points,
    velocity_from_path,
)
from esec.errors import DatasetError, ParameterError
from esec.learn.predict import prediction_power
from esec.learn.recogniser import EarlyPrediction, labels_of
from esec.learn.samples import Sample
from esec.params import Params, default_params

__all__ = [
    "FEATURES",
    "UNDECIDED",
    "HMMClassifier",
    "HMMMethod",
    "prediction_frame_from_membership",
    "prediction_power_from_frame",
    "trajectory_from_sample",
    "window_frames_from_fps",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
StrArray = npt.NDArray[np.str_]

#: The three observation streams, in the order of every ``(3, ...)`` array here.
FEATURES: tuple[str, str, str] = ("orientation", "velocity", "location")
#: Membership entry of a window before the hand has made one path step: no decision.
UNDECIDED: str = ""
#: DTW medoids are searched among at most this many samples of a class (cost is quadratic).
_MAX_MEDOID_CANDIDATES = 40


def window_frames_from_fps(fps: float, params: Params) -> int:
    """δ in frames: ``round(params.hmm_prediction_window · fps)``, at least 1 (thesis
    App. B.0.1: 10 frames at 30 fps; spec-notes "Baselines" for scaling with fps)."""
    return max(1, round(params.hmm_prediction_window * fps))


def prediction_frame_from_membership(
    membership: Sequence[str] | StrArray, true_label: str, delta: int
) -> int | None:
    """θ, the frame (0-based, from the hand's first appearance) at which the action counts
    as predicted: the start ``(w - 1)·δ`` of the first window ``w`` (1-based) from which
    every entry of the membership array equals ``true_label``; ``None`` when the last
    entry is wrong (thesis App. B.0.1, Fig. 12: correct from the 6th window → frame 5·δ)."""
    if isinstance(delta, bool) or not isinstance(delta, int | np.integer) or delta < 1:
        raise ParameterError(f"delta: expected a window length in frames >= 1, got {delta!r}")
    m = np.asarray(membership, dtype=np.str_)
    if m.ndim != 1:
        raise ParameterError(f"membership: expected a 1-D array of labels, got shape {m.shape}")
    if m.size == 0 or m[-1] != true_label:
        return None
    wrong = np.flatnonzero(m != true_label)
    start = 0 if wrong.size == 0 else int(wrong[-1]) + 1
    return start * int(delta)


def prediction_power_from_frame(frame: int, n_frames: int) -> float:
    """P_F = (1 − θ/N)·100 (thesis App. B, eq. 17)."""
    if n_frames < 1:
        raise ParameterError(f"n_frames: expected at least 1 frame, got {n_frames}")
    if not 0 <= frame <= n_frames:
        raise ParameterError(f"frame: expected 0 <= frame <= {n_frames}, got {frame}")
    return (1.0 - frame / n_frames) * 100.0


@dataclass(frozen=True, slots=True, eq=False)
class _Quantiser:
    """Bin edges learned from the training speeds and locations."""

    velocity: FloatArray
    distance: FloatArray
    height: FloatArray
    n_location_bins: int

    @property
    def n_symbols(self) -> tuple[int, int, int]:
        return (N_ORIENTATIONS, len(self.velocity) + 1, self.n_location_bins**2)

    def observations(self, path: HandPath) -> IntArray:
        """The ``(3, K-1)`` symbols of a path (rows in :data:`FEATURES` order)."""
        if path.n_steps == 0:
            return np.zeros((3, 0), dtype=np.int64)
        loc = location_from_path(path)
        rho = quantised_from_values(loc[:, 0], self.distance)
        h = quantised_from_values(loc[:, 1], self.height)
        return np.stack(
            [
                orientation_from_path(path),
                quantised_from_values(velocity_from_path(path), self.velocity),
                rho * self.n_location_bins + h,
            ]
        )


@dataclass(slots=True)
class _ForwardCache:
    """Forward variables of the last scored observation sequence, so that a longer prefix
    sharing its first symbols resumes instead of starting over (exact, only faster)."""

    obs: IntArray = field(default_factory=lambda: np.zeros((3, 0), dtype=np.int64))
    alpha: list[FloatArray] = field(default_factory=list)
    loglik: list[FloatArray] = field(default_factory=list)


@dataclass(frozen=True, slots=True, eq=False)
class _Stacked:
    """All trained models as arrays: ``start (3, C, S)``, ``trans (3, C, S, S)``,
    ``emission[f] (C, S, V_f)``; one scaled forward pass scores all 3·C models."""

    start: FloatArray
    trans: FloatArray
    emission: tuple[FloatArray, FloatArray, FloatArray]

    def loglik(self, obs: IntArray, cache: _ForwardCache | None = None) -> FloatArray:
        """log P(obs_f | model f, c) as ``(3, C)`` (zeros for an empty sequence)."""
        n = obs.shape[1]
        start_t = 0
        alphas: list[FloatArray] = []
        logliks: list[FloatArray] = []
        if cache is not None:
            m = min(n, cache.obs.shape[1])
            same = np.all(obs[:, :m] == cache.obs[:, :m], axis=0)
            start_t = m if same.all() else int(np.argmin(same))
            alphas, logliks = cache.alpha[:start_t], cache.loglik[:start_t]
        if n == 0:
            return np.zeros(self.start.shape[:2])
        # Emission probabilities of the observed symbols, (T, 3, C, S), gathered at once.
        emit = np.stack(
            [np.moveaxis(self.emission[f][:, :, obs[f, start_t:]], 2, 0) for f in range(3)],
            axis=1,
        )
        for t in range(start_t, n):
            if t == 0:
                alpha = self.start * emit[0]
                total = np.zeros(self.start.shape[:2])
            else:
                alpha = np.einsum("fcs,fcst->fct", alphas[t - 1], self.trans) * emit[t - start_t]
                total = logliks[t - 1]
            scale = alpha.sum(axis=-1)
            alphas.append(alpha / scale[..., None])
            logliks.append(total + np.log(scale))
        if cache is not None:
            cache.obs, cache.alpha, cache.loglik = obs, alphas, logliks
        return np.asarray(logliks[n - 1], dtype=np.float64)


def _fuse(loglik: FloatArray) -> int:
    """Majority vote of the three per-feature decisions (thesis App. B, after [46]); when
    all three differ, the class with the largest sum over features of log-posteriors
    (per-feature softmax of the log-likelihoods, equal priors)."""
    votes = np.argmax(loglik, axis=1)
    counts = np.bincount(votes, minlength=loglik.shape[1])
    if counts.max() >= 2:
        return int(np.argmax(counts))
    return int(np.argmax(_log_posterior(loglik).sum(axis=0)))


def _log_posterior(loglik: FloatArray) -> FloatArray:
    mx = loglik.max(axis=-1, keepdims=True)
    return np.asarray(
        loglik - mx - np.log(np.exp(loglik - mx).sum(axis=-1, keepdims=True)), dtype=np.float64
    )


def _states_from_alignment(seqs: Sequence[FloatArray], n_states: int, seed: int) -> list[IntArray]:
    """Initial left-right state of every observation: DTW-align each sequence of a class
    to the class medoid and cut the medoid into ``n_states`` equal parts. Executions of
    different speed land in the same states (the DTW speed normalisation of [46];
    spec-notes "Baselines")."""
    from dtaidistance import dtw_ndim

    rng = np.random.default_rng(seed)
    cand = np.arange(len(seqs))
    if len(cand) > _MAX_MEDOID_CANDIDATES:
        cand = np.sort(rng.choice(cand, _MAX_MEDOID_CANDIDATES, replace=False))
    sub = [np.ascontiguousarray(seqs[int(i)], dtype=np.float64) for i in cand]
    dist = np.asarray(dtw_ndim.distance_matrix_fast(sub), dtype=np.float64)
    dist[~np.isfinite(dist)] = 0.0
    template = sub[int(np.argmin((dist + dist.T).sum(axis=1)))]
    states = []
    for s in seqs:
        path = np.asarray(
            dtw_ndim.warping_path(np.ascontiguousarray(s), template, use_c=True), dtype=np.int64
        )
        sums = np.bincount(path[:, 0], weights=path[:, 1], minlength=len(s))
        cnt = np.bincount(path[:, 0], minlength=len(s))
        j = sums / np.maximum(cnt, 1)
        st = np.minimum((j * n_states / len(template)).astype(np.int64), n_states - 1)
        states.append(np.maximum.accumulate(st))
    return states


def _initial_model(
    obs: Sequence[IntArray], states: Sequence[IntArray], n_states: int, n_symbols: int, pc: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Start, left-right transition and emission estimates from the aligned states."""
    emis = np.full((n_states, n_symbols), pc)
    stay = np.ones(n_states)
    move = np.ones(n_states)
    for o, s in zip(obs, states, strict=True):
        np.add.at(emis, (s, o), 1.0)
        adv = s[1:] > s[:-1]
        np.add.at(stay, s[:-1][~adv], 1.0)
        np.add.at(move, s[:-1][adv], 1.0)
    trans = np.zeros((n_states, n_states))
    p_stay = stay / (stay + move)
    idx = np.arange(n_states - 1)
    trans[idx, idx] = p_stay[:-1]
    trans[idx, idx + 1] = 1.0 - p_stay[:-1]
    trans[-1, -1] = 1.0
    start = np.zeros(n_states)
    start[0] = 1.0
    return start, trans, emis / emis.sum(axis=1, keepdims=True)


class HMMClassifier(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """Object-free action classifier on hand trajectories (thesis App. B), a scikit-learn
    estimator: ``fit(X, y)`` on :class:`HandTrajectory` objects and labels returns
    ``self``; learned attributes end in ``_``.

    ``n_states`` states per left-right HMM ([40] uses a left-right banded topology: each
    state goes to itself or the next); ``n_iter`` Baum–Welch iterations; ``random_state``
    fixes every random choice; ``params`` carries the preprocessing thresholds
    (``hmm_*`` fields of :class:`esec.params.Params`; None: the defaults).

    Learned: ``classes_`` (sorted labels), ``models_`` (per class, the three
    ``CategoricalHMM`` of :data:`FEATURES`), ``velocity_edges_``, ``distance_edges_``,
    ``height_edges_``, ``skipped_`` (sources of training samples without one path step),
    ``majority_class_`` (the most frequent training class, the answer without evidence).
    """

    def __init__(
        self,
        n_states: int = 10,
        *,
        n_iter: int = 15,
        random_state: int = 0,
        params: Params | None = None,
    ) -> None:
        self.n_states = n_states
        self.n_iter = n_iter
        self.random_state = random_state
        self.params = params

    def _check_params(self) -> Params:
        for name, value in (("n_states", self.n_states), ("n_iter", self.n_iter)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name}: expected an integer >= 1, got {value!r}")
        rs = self.random_state
        if isinstance(rs, bool) or not isinstance(rs, int):
            raise ParameterError(f"random_state: expected an integer, got {rs!r}")
        if self.params is not None and not isinstance(self.params, Params):
            raise ParameterError(
                f"params: expected esec.params.Params, got {type(self.params).__name__}"
            )
        return self.params if self.params is not None else default_params()

    # -- training ---------------------------------------------------------------------

    def fit(self, X: Sequence[HandTrajectory], y: Sequence[str]) -> Self:
        """Train one HMM per class and feature by Baum–Welch (thesis App. B, [40])."""
        from hmmlearn.hmm import CategoricalHMM

        params = self._check_params()
        trajs = _checked_trajectories(X)
        labs = list(y) if not isinstance(y, str) else [y]
        if len(labs) != len(trajs):
            raise DatasetError(
                f"labels: expected one label per trajectory ({len(trajs)}), got {len(labs)}"
            )
        for i, lab in enumerate(labs):
            if not isinstance(lab, str | np.str_) or not lab:
                raise DatasetError(
                    f"{trajs[i].source}: label: expected a non-empty string, got {lab!r}"
                )
        paths = [path_from_trajectory(t, params) for t in trajs]
        usable = [i for i, p in enumerate(paths) if p.n_steps > 0]
        classes = np.array(sorted(set(map(str, labs))), dtype=np.str_)
        if len(classes) < 2:
            raise DatasetError(f"labels: expected at least 2 classes, got {classes.tolist()}")
        kept = np.array([str(labs[i]) for i in usable], dtype=np.str_)
        missing = sorted(set(classes.tolist()) - set(kept.tolist()))
        if missing:
            raise DatasetError(
                f"class {missing[0]!r}: no training trajectory moves the hand by one path "
                f"step ({params.hmm_resample_step} m); cannot train its HMMs"
            )
        used = [paths[i] for i in usable]
        speeds = np.concatenate([velocity_from_path(p) for p in used])
        locs = np.concatenate([location_from_path(p) for p in used])
        nb = params.hmm_location_bins
        quant = _Quantiser(
            edges_from_values(speeds, params.hmm_velocity_bins),
            edges_from_values(locs[:, 0], nb),
            edges_from_values(locs[:, 1], nb),
            nb,
        )
        obs = [quant.observations(p) for p in used]
        n_symbols = quant.n_symbols
        pc = params.hmm_emission_pseudocount
        models: list[tuple[Any, Any, Any]] = []
        for ci, cls in enumerate(classes):
            members = np.flatnonzero(kept == cls)
            seqs = [_positions(used[i]) for i in members]
            states = _states_from_alignment(seqs, self.n_states, self.random_state + ci)
            per_feature = []
            for f in range(3):
                fo = [obs[i][f] for i in members]
                start, trans, emis = _initial_model(fo, states, self.n_states, n_symbols[f], pc)
                model = CategoricalHMM(
                    n_components=self.n_states,
                    n_features=n_symbols[f],
                    emissionprob_prior=1.0 + pc,
                    n_iter=self.n_iter,
                    tol=1e-3,
                    params="te",
                    init_params="",
                    implementation="scaling",
                    random_state=self.random_state,
                )
                model.startprob_, model.transmat_, model.emissionprob_ = start, trans, emis
                with _quiet_hmmlearn():
                    model.fit(np.concatenate(fo)[:, None], [len(o) for o in fo])
                per_feature.append(model)
            models.append((per_feature[0], per_feature[1], per_feature[2]))
        self.classes_: StrArray = classes
        self.models_: tuple[tuple[Any, Any, Any], ...] = tuple(models)
        self.velocity_edges_: FloatArray = quant.velocity
        self.distance_edges_: FloatArray = quant.distance
        self.height_edges_: FloatArray = quant.height
        self.skipped_: tuple[str, ...] = tuple(
            trajs[i].source for i in range(len(trajs)) if i not in set(usable)
        )
        counts = np.array([np.sum(kept == c) for c in classes])
        self.majority_class_: str = str(classes[int(np.argmax(counts))])
        self.params_: Params = params
        self.quantiser_: _Quantiser = quant
        self.stacked_: _Stacked = _Stacked(
            np.array([[m[f].startprob_ for m in models] for f in range(3)]),
            np.array([[m[f].transmat_ for m in models] for f in range(3)]),
            (
                np.array([m[0].emissionprob_ for m in models]),
                np.array([m[1].emissionprob_ for m in models]),
                np.array([m[2].emissionprob_ for m in models]),
            ),
        )
        return self

    # -- scoring ----------------------------------------------------------------------

    def log_likelihoods(self, X: Sequence[HandTrajectory]) -> FloatArray:
        """Forward log-likelihoods ``(n, 3, C)``: sample, feature (:data:`FEATURES`),
        class (``classes_``). A trajectory without a path step scores 0 everywhere."""
        return self._scored(X)[0]

    def score_samples(self, X: Sequence[HandTrajectory]) -> FloatArray:
        """Fused class scores ``(n, C)``: the sum over the three features of the
        per-feature log-posteriors (equal priors), the tie-break of the vote."""
        return np.asarray(_log_posterior(self.log_likelihoods(X)).sum(axis=1))

    def predict(self, X: Sequence[HandTrajectory]) -> StrArray:
        """The majority-vote class of each whole trajectory. A hand that never moves one
        path step gets the most frequent training class (there is no evidence)."""
        ll, steps = self._scored(X)
        return np.array(
            [str(self.classes_[_fuse(ll[i])]) if steps[i] else self.majority_class_
             for i in range(len(ll))],
            dtype=np.str_,
        )

    def _scored(self, trajectories: Sequence[HandTrajectory]) -> tuple[FloatArray, IntArray]:
        """Log-likelihoods ``(n, 3, C)`` and the number of path steps of each sample."""
        check_is_fitted(self)
        stacked, quant = self.stacked_, self.quantiser_
        trajs = _checked_trajectories(trajectories, need_visible=True)
        out = np.zeros((len(trajs), 3, len(self.classes_)))
        steps = np.zeros(len(trajs), dtype=np.int64)
        for i, t in enumerate(trajs):
            obs = quant.observations(path_from_trajectory(t, self.params_))
            out[i], steps[i] = stacked.loglik(obs), obs.shape[1]
        return out, steps

    def membership(self, trajectory: HandTrajectory) -> StrArray:
        """The membership array (thesis App. B.0.1, Fig. 12): for windows ``w = 1 ..
        ⌊N/δ⌋ + 1`` the class recognised on frames ``[0, min(w·δ, N))`` from the hand's
        first appearance, :data:`UNDECIDED` while the hand has not made one path step.
        Each entry uses only frames before its window's end (causal)."""
        check_is_fitted(self)
        stacked, quant = self.stacked_, self.quantiser_
        (traj,) = _checked_trajectories([trajectory], need_visible=True)
        n = traj.n_frames
        delta = window_frames_from_fps(traj.fps, self.params_)
        cache = _ForwardCache()
        out: list[str] = []
        last_end = -1
        for w in range(1, n // delta + 2):
            end = min(w * delta, n)
            if end == last_end:
                out.append(out[-1])
                continue
            last_end = end
            obs = quant.observations(path_from_trajectory(traj, self.params_, end=end))
            if obs.shape[1] == 0:
                out.append(UNDECIDED)
                continue
            out.append(str(self.classes_[_fuse(stacked.loglik(obs, cache))]))
        return np.array(out, dtype=self.classes_.dtype if out else np.str_)


@contextmanager
def _quiet_hmmlearn() -> Iterator[None]:
    """Silence hmmlearn's "Model is not converging" log lines during one fit: with the
    emission pseudo-count Baum–Welch maximises the posterior, while the monitor watches
    the likelihood, which may dip by round-off; the message would only alarm users."""
    logger = logging.getLogger("hmmlearn.base")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def _positions(path: HandPath) -> FloatArray:
    """Step end points relative to the start in the heading frame, the sequence that DTW
    aligns (translation- and heading-free, like the features)."""
    return np.ascontiguousarray(local_from_path(path)[1:])


def _checked_trajectories(
    trajectories: Sequence[HandTrajectory], need_visible: bool = False
) -> list[HandTrajectory]:
    if isinstance(trajectories, HandTrajectory):
        trajectories = [trajectories]
    try:
        items = list(trajectories)
    except TypeError:
        raise DatasetError(
            "trajectories: expected a sequence of HandTrajectory, "
            f"got {type(trajectories).__name__}"
        ) from None
    for i, t in enumerate(items):
        if not isinstance(t, HandTrajectory):
            raise DatasetError(
                f"trajectories[{i}]: expected a HandTrajectory "
                f"(esec.baselines.trajectory_from_points), got {type(t).__name__}"
            )
        if need_visible and t.n_frames == 0:
            raise DatasetError(f"{t.source}: hand trajectory: the hand is never visible")
    if not items:
        raise DatasetError("trajectories: expected at least one trajectory, got none")
    return items


class HMMMethod(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """The HMM baseline as a recogniser of samples (:class:`esec.learn.recogniser.
    Recogniser`), the method ``"hmm"`` of :data:`esec.learn.registry.METHODS`. It sees each
    sample's ``hand_track`` between the sample's ``first`` and ``last`` frames (the span
    the ESEC's prediction power uses, so the three methods divide by the same action
    length) and reports P_F with the same function.

    ``classifier``: the unfitted :class:`HMMClassifier` to clone (None: the defaults).
    Learned: ``classifier_``, ``classes_``.
    """

    def __init__(self, classifier: HMMClassifier | None = None) -> None:
        self.classifier = classifier

    @property
    def name(self) -> str:
        return "hmm"

    def fit(self, X: Sequence[Sample], y: Sequence[str] | None = None) -> HMMMethod:
        samples = list(X)
        trajs = [trajectory_from_sample(s) for s in samples]
        base = self.classifier if self.classifier is not None else HMMClassifier()
        self.classifier_: HMMClassifier = clone(base).fit(trajs, labels_of(samples, y))
        self.classes_: StrArray = self.classifier_.classes_
        return self

    def predict(self, X: Sequence[Sample]) -> StrArray:
        """The whole-recording label of every sample (a hand never seen gets the most
        frequent training class: there is no evidence)."""
        check_is_fitted(self)
        model = self.classifier_
        out = []
        for s in X:
            traj = trajectory_from_sample(s)
            out.append(
                model.majority_class_ if traj.n_frames == 0 else str(model.predict([traj])[0])
            )
        return np.array(out, dtype=np.str_)

    def predict_early(self, sample: Sample) -> EarlyPrediction:
        """The last membership entry is the label; the decision frame is the start of the
        window from which it holds to the end (App. B.0.1)."""
        check_is_fitted(self)
        model = self.classifier_
        traj = trajectory_from_sample(sample)
        membership = model.membership(traj) if traj.n_frames else np.array([UNDECIDED])
        label = str(membership[-1])
        if label == UNDECIDED:  # the hand never made a step: no evidence, no prediction
            return EarlyPrediction(model.majority_class_, sample.last, 0.0)
        delta = window_frames_from_fps(traj.fps, model.params_)
        theta = prediction_frame_from_membership(membership, label, delta)
        frame = traj.first + (0 if theta is None else theta)
        return EarlyPrediction(label, frame, prediction_power(frame, sample.first, sample.last))


def trajectory_from_sample(sample: Sample) -> HandTrajectory:
    """The sample's hand track restricted to its ``first .. last`` frames."""
    if sample.hand_track is None:
        raise DatasetError(
            f"{sample.name}: no hand track; the HMM baseline needs the hand's trajectory"
        )
    points = np.array(sample.hand_track, dtype=np.float64)
    if points.ndim == 2:
        points[: max(0, sample.first)] = np.nan
        points[sample.last + 1 :] = np.nan
    return trajectory_from_points(points, sample.fps, sample.name)
