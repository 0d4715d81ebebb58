"""One frozen object that carries every threshold of the method.

Defaults are the thesis' values; where the thesis prints two values or a broken formula, the
choice and its reason are in ``docs/spec-notes.md`` (section named in each field's comment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from esec.errors import ParameterError

__all__ = ["AROUND_RULES", "DEFAULT_PROFILE", "DYNAMIC_DISTANCES", "DYNAMIC_RULES",
           "HAND_SUPPORT_RULES", "MAVRE", "PROFILES", "ROBUST", "SIMILARITY_FLOORS",
           "Params", "changed_parameters", "default_params"]

#: The distances the dynamic relations' GC/MA/S test may measure (``Params.dynamic_distance``).
DYNAMIC_DISTANCES: tuple[str, ...] = ("centre", "gap")
#: The readings of Around a static relation may use (``Params.around``).
AROUND_RULES: tuple[str, ...] = ("faces", "lateral")
#: What "moves" measures (``Params.movement_measure``).
MOVEMENT_MEASURES: tuple[str, ...] = ("displacement", "range")
#: What a hand's box lying on an object's box says (``Params.hand_support``).
HAND_SUPPORT_RULES: tuple[str, ...] = ("at_once", "at_rest")
#: The tests Getting close / Moving apart may use (``Params.dynamic_rule``).
DYNAMIC_RULES: tuple[str, ...] = ("window", "trend")
#: The calibrated rule's similarity floors (``Params.similarity_floor``): fitted on each
#: class' own held-out recordings, fitted against left-out classes, or none.
SIMILARITY_FLOORS: tuple[str, ...] = ("own", "left-out", "none")
#: What dates an event column (``Params.event_date``): the first frame a touch begins when
#: one begins in it, or the change that opened it.
EVENT_DATES: tuple[str, ...] = ("touch", "first")
#: The parameters that name one of a closed set of rules, and that set.
_CHOICES: dict[str, tuple[str, ...]] = {
    "dynamic_distance": DYNAMIC_DISTANCES,
    "movement_measure": MOVEMENT_MEASURES,
    "hand_support": HAND_SUPPORT_RULES,
    "dynamic_rule": DYNAMIC_RULES,
    "around": AROUND_RULES,
    "similarity_floor": SIMILARITY_FLOORS,
    "event_date": EVENT_DATES,
}


@dataclass(frozen=True, slots=True)
class Params:
    """Thresholds of relation extraction and chain building.

    Lengths are in metres, times in seconds.
    """

    #: Two boxes closer than this (gap distance) touch. 5 mm by default; the thesis
    #: detects collisions between point clouds without printing a tolerance (§4.5).
    contact_tolerance: float = 0.005
    #: Objects whose box centres are further apart are not neighbours: SSR O, DSR Q
    #: (thesis ch. 2 §III-C: T = 1 m).
    neighbour_radius: float = 1.0
    #: |distance change| over the window below which a non-touching pair is Stable, above
    #: which it is Getting close / Moving apart (thesis §4.5 eq. 1-2, xi = 0.1 m; the text's
    #: "1 cm" is used for movement instead: spec-notes "GC/MA/S threshold").
    distance_threshold: float = 0.1
    #: An object whose box centre moves more than this over the window counts as moving
    #: (P3/P4 of thesis §4.5 eq. 2, "O_i^f != O_i^{f+theta}"; spec-notes "movement").
    movement_threshold: float = 0.01
    #: Length of the dynamic-relation window in seconds; K = round(window * fps) frames
    #: (thesis §4.5: K = 0.5 mu).
    dynamic_window: float = 0.5
    #: Inside needs the bottom of the inner box more than this below the top of the outer
    #: one (thesis §4.5 prints a strict "<", i.e. 0; 1 µm keeps round-off from making a box
    #: resting on another "inside" it: spec-notes "Relations", Inside).
    inside_margin: float = 1e-6
    #: Temporal filter: a relation change is accepted once it has held this many frames.
    #: 1 means off and reproduces the thesis exactly (spec-notes "temporal filter").
    min_hold_frames: int = 1
    #: Event window in seconds: changes that begin within this time of the change that
    #: opened a column belong to the same column (one event), whose symbols are those at the
    #: end of the window. 0 means off: a new column at every change, as the thesis prints
    #: (§4.2). The thesis' ideal chains change several rows in one column where a 30 fps
    #: extractor sees them some frames apart (spec-notes "Event window").
    event_window: float = 0.0
    #: Settling of an event's dynamic rows, in seconds (at least the event window; 0 = off).
    #: The thesis compares frame f with f + θ (§4.5 eq. 1-2), so the dynamic relation of an
    #: event is known only a dynamic window after it; our causal window looks back. A
    #: column goes on past its event window while only dynamic rows change, for up to this
    #: long, and takes their symbols at its end; a touch or static change ends it first
    #: (and opens the next column). Spec-notes "Settling".
    dynamic_settling: float = 0.0
    #: The frame an event column starts at (``chain.frames``) when the event window joins
    #: several changes: "touch", the first frame a touch begins if one begins in it (a
    #: cube that slows down 0.2 s before it lands is dated at its landing), else the change
    #: that opened it; "first", always the change that opened it. Only the date moves: the
    #: columns, their symbols and the frames they are known at are the same. Spec-notes
    #: "Event date".
    event_date: str = "touch"
    #: Prediction by similarity (thesis §4.10) decides when the best class leads every
    #: other class by more than this many percentage points; 0 is the thesis' rule (any
    #: lead; a tie waits for the next column). Spec-notes "Prediction rule".
    prediction_margin: float = 0.0
    #: Prediction by identical prefixes decides once every remaining candidate belongs to
    #: one class and at least this many remain; 1 is the thesis' rule.
    prediction_min_candidates: int = 1
    #: What the Getting close / Moving apart test measures (thesis §4.5 eq. 1-2): "centre",
    #: the distance of the AABB centres as the formula prints, or "gap", the box gap
    #: distance that ch. 2's prose names ("the distance between two objects' AABB"); with
    #: "gap" a lift off a large table is Moving apart (spec-notes "Simulator", dynamic
    #: distance). The neighbour test stays on centres either way.
    dynamic_distance: str = "centre"
    #: What Around covers (thesis §4.5): "faces", the printed rule (the boxes overlap on
    #: the two other axes, the exception conditions), so that a neighbour placed
    #: diagonally has no relation (O); or "lateral", the prose of §4.5 ("Ar includes the
    #: space located lateral to the object in a limited radius ... does not cover vertical
    #: neighbourhood areas like Above or Below"): a neighbour in no other relation is
    #: Around (ArT when touching). The thesis' matrices never show O for a pair of
    #: neighbours (spec-notes "Relations", Around).
    around: str = "faces"
    #: Hierarchical clustering cuts the complete-linkage tree here: actions closer than
    #: this distance 1 - Sim/100 share a cluster (thesis §4.8: 0.5, "50% similarity").
    cluster_cut_distance: float = 0.5
    #: Online clustering joins an existing cluster when the best similarity (percent) is
    #: above this (thesis ch. 2 §III-E Fig. 7, epsilon; §IV-C: 57% on MANIAC).
    online_cluster_threshold: float = 57.0
    #: HMM baseline: Douglas–Peucker tolerance on the hand trajectory in metres (thesis
    #: App. B uses DP "for removing noise" without a value: spec-notes "Baselines").
    hmm_dp_epsilon: float = 0.01
    #: HMM baseline: arc-length spacing of the resampled hand path in metres, the speed
    #: normalisation of the observation count (spec-notes "Baselines").
    hmm_resample_step: float = 0.02
    #: HMM baseline: number of velocity symbols (quantile bins of the training speeds).
    hmm_velocity_bins: int = 5
    #: HMM baseline: bins per location coordinate (horizontal distance and height from the
    #: hand's start point); the location alphabet has the square of this many symbols.
    hmm_location_bins: int = 4
    #: HMM baseline: pseudo-count added to every emission count in Baum–Welch, so that a
    #: symbol unseen in training does not make a likelihood zero.
    hmm_emission_pseudocount: float = 0.1
    #: HMM prediction window δ in seconds, frames = round(δ·fps) (thesis App. B.0.1:
    #: δ = 10 frames at 30 fps).
    hmm_prediction_window: float = 1 / 3
    #: Real data: resting heights of objects within this of each other lie on one
    #: support plane (the inferred Ground; not in the thesis, spec-notes "Real data").
    ground_cluster_tolerance: float = 0.03
    #: Real data: the inferred Ground's top face is this percentile of the bottoms of the
    #: objects resting on it (frames not held): low, so that resting boxes seldom sink into
    #: the slab (which would read Inside), while those within contact_tolerance above touch
    #: (spec-notes "Real data").
    ground_top_percentile: float = 5.0
    #: Real data: coordinates whose median magnitude exceeds this are millimetres (a table-top
    #: scene in metres stays within a few metres of the sensor; spec-notes "Real data").
    millimetre_magnitude: float = 20.0
    #: Episodes: contact gaps of the hand shorter than this (seconds) do not end an episode
    #: (re-grasps, tracker drop-outs; spec-notes "Real data").
    episode_merge_gap: float = 0.5
    #: Episodes: contacts shorter than this (seconds) are brushes, not manipulations.
    episode_min_contact: float = 0.2
    #: Episodes: approach and retreat kept before the first touch and after the release
    #: (seconds); the dynamic window of the thesis (0.5 s) so that an episode's chain starts
    #: with the hand free and settled.
    episode_padding: float = 0.5
    #: Grammar denoising: probability that an observed cell is wrong for one unit of
    #: duration (the noise model of the event-level decoder, ``esec.denoise``; spec-notes
    #: "Denoising").
    denoise_cell_error: float = 0.05
    #: Grammar denoising: units of evidence one column counts for where columns carry no
    #: duration (key-frame graphs, the library's chains); 4 keeps every library chain as it
    #: is under the library grammar (tested).
    denoise_event_weight: float = 4.0
    #: Grammar denoising: seconds of a timed column that count as one unit of evidence
    #: (a column shorter than this counts one; spec-notes "Denoising").
    denoise_event_seconds: float = 0.5
    #: Grammar denoising: the log-odds (nats) by which rejecting an observed column as noise
    #: must beat keeping it (the conservative decision rule; spec-notes "Denoising").
    denoise_margin: float = 16.0
    #: Grammar denoising: log-ratio (nats per unit of duration) by which a column of the
    #: event vocabulary one cell away must outnumber the observed column in the training
    #: chains to replace it as a whole (0 = off; 3: e³ ≈ 20 times as often per unit, where
    #: the true events' rare forms are kept; spec-notes "Denoising", "Event vocabulary").
    denoise_vocabulary_ratio: float = 3.0
    #: Grammar denoising: an object missing (all its pairs A) for at most this many units
    #: of duration (``denoise_event_seconds``) while present before and after is a tracker
    #: drop-out: a pair seen in the same relations before and after keeps them through it
    #: (one whose relations changed is left as observed; 0 = off; spec-notes "Denoising").
    denoise_dropout_units: float = 2.0
    #: Grammar denoising: the event-level decoder keeps a column that at least this many
    #: columns of the other training chains hold: an event other recordings make is no
    #: blip of this one (0 = off; spec-notes "Denoising", "What the decoder may reject").
    denoise_keep_seen: int = 1
    #: Grammar denoising, whole-chain classification: weight of the observed chain's
    #: similarities beside the denoised chain's (2: the observed reading counts twice;
    #: 1: both alike; 0: the denoised chain alone, thesis §4.6, ties still broken by the
    #: observed chains; spec-notes "Denoising", "Both readings").
    denoise_observed_weight: float = 2.0
    #: Grammar learned from data: weight, in transitions per symbol, of the library's
    #: probabilities as the prior of each rule (thesis Appendix A; spec-notes "Denoising").
    grammar_prior_weight: float = 5.0
    # Robust relations (not in the thesis; spec-notes "Robust relations"). The defaults
    # switch every one of them off, so Params() is the literal thesis; ROBUST turns them on.
    #: Hysteresis of contact: a touch that began at ``contact_tolerance`` ends only when the
    #: gap exceeds ``contact_tolerance + contact_release``.
    contact_release: float = 0.0
    #: Hysteresis of "moves": an object starts moving above ``movement_threshold`` and
    #: stops below this fraction of it (1 = no hysteresis).
    movement_release: float = 1.0
    #: What "moves" measures over the dynamic window: "displacement", the distance between
    #: the centre now and a window ago (thesis §4.5, P3: O_i^f != O_i^(f+θ)); "range", the
    #: largest distance between the centre now and any centre of the window, so that an
    #: object going back and forth (sawing, stirring, shaking at about one cycle per
    #: window) is not taken for one at rest. Spec-notes "Back-and-forth motion".
    movement_measure: str = "displacement"
    #: "Moves" also stops when the centre stayed within the release speed over the last
    #: ``stop_window`` seconds (``movement_release * movement_threshold`` per dynamic
    #: window, scaled to the shorter window): over the dynamic window alone an object that
    #: came to rest still counts as moving for most of a window after it stopped, and a
    #: short rest (a knife set on what it will chop) is never seen. 0 = off (the thesis'
    #: window only). Spec-notes "Seeing a stop".
    stop_window: float = 0.0
    #: The range of ``movement_measure`` is a maximum over the window's frames, so tracker
    #: noise raises it more than one displacement: its tolerances take this many more
    #: times the noise term (``noise_scale`` times the measured noise).
    range_noise: float = 1.0
    #: Hysteresis of GC/MA/S: Getting close / Moving apart start at |Δ| > ξ and return to S
    #: when |Δ| falls below this fraction of ξ (1 = no hysteresis).
    distance_release: float = 1.0
    #: Time constant (seconds) of the causal exponential smoothing of the boxes of noisy
    #: box recordings (0 = off; exact recordings are never smoothed).
    smoothing_time: float = 0.0
    #: Minimum duration (seconds) of a pair's (touch, static, dynamic) triple: a change is
    #: accepted once the new triple has held this long (0 = off; in seconds, not frames, so
    #: that 15 and 90 fps give the same chain).
    min_duration: float = 0.0
    #: Tolerances (contact, movement, distance change) grow by this many times the measured
    #: gap noise of the recording (esec.tracker_noise); 0 = the noise is not measured.
    noise_scale: float = 0.0
    #: The GC/MA/S threshold ξ grows by this many times the measured noise (ξ = 0.1 m is
    #: large beside any tracker's jitter, so the robust profile leaves it alone).
    distance_noise_scale: float = 0.0
    #: A recording whose measured gap noise is at most this (metres) is exact: exact
    #: contact tests, no smoothing, no co-motion evidence.
    noise_floor: float = 1e-4
    #: Seconds from the start over which the noise is measured, then frozen (causal).
    noise_window: float = 2.0
    #: Contact from evidence for noisy box trackers: a pair within the contact tolerance
    #: touches when one rests on the other (vertical contact) or once they have moved
    #: together (relative displacement over the window at most this fraction of the
    #: larger displacement; then until they separate). 0 = off (every overlap touches).
    comotion_ratio: float = 0.0
    #: Contact needs that evidence on recordings whose measured box-size spread exceeds
    #: this (metres): boxes fitted to camera segments grow over their neighbours; rigid
    #: trackers (motion capture, VR), whose boxes keep their size, keep the exact test.
    evidence_noise: float = 0.0003
    #: Contact from evidence, arrival: a hand that came from further than this gap (metres)
    #: and stops at an object (relative displacement over ``rest_window`` within the
    #: movement threshold) holds it, even before it moves it (a grasp, a hold).
    approach_gap: float = 0.03
    #: The short window (seconds) of arrival and departure: "at rest relative to each
    #: other" and "moves away from it" are measured over it.
    rest_window: float = 0.2
    #: Contact from evidence, departure: while the boxes still overlap, a touch from
    #: evidence ends when one of the two moves more than this (metres) relative to the
    #: other over ``rest_window`` while the other rests (the hand lets go and leaves).
    departure_distance: float = 0.02
    #: Contact from evidence: an object held (moved with the hand, or arrived at) stays
    #: held while the gap stays within the leave tolerance plus this (metres): a camera
    #: segments a held whisk in a bowl as a box centimetres below the hand.
    hold_slack: float = 0.0
    #: Contact from evidence at a distance: a pair whose gap is within the leave tolerance
    #: plus this (metres) and that moves together while one of the two touches nothing
    #: else is held (a camera segments a stirring whisk centimetres from the hand that holds
    #: it); a hand already touching something moves that. 0 = off.
    reach_comotion: float = 0.0
    #: Contact from evidence, support of a hand: "at_once", a hand whose box lies on an
    #: object's touches it like any object resting on another; "at_rest", only while the
    #: two are at rest relative to each other (relative displacement over ``rest_window``
    #: within the movement threshold). Gravity makes a box resting on another a contact,
    #: but a hand is carried by its arm: a hand reaching down to an object overlaps its
    #: box from above before it stops at it (spec-notes "Robust relations").
    hand_support: str = "at_once"
    #: The Getting close / Moving apart test. "window": thesis §4.5 eq. 1-2, the distance
    #: changed by more than ``distance_threshold`` over the dynamic window, which is a
    #: speed (20 cm/s at ξ = 0.1 m and K = 0.5 s: a slow lift or approach is Stable).
    #: "trend": free of the speed, the distance has changed by more than
    #: ``trend_distance`` since its extreme of the last ``trend_window`` seconds and is
    #: still changing (by more than ``trend_rate`` over the dynamic window); it stops when
    #: the change over the window falls below ``distance_release`` times ``trend_rate``.
    #: Spec-notes "Speed-free Getting close / Moving apart".
    dynamic_rule: str = "window"
    #: The change of distance (metres) since the window's extreme that makes a trend.
    trend_distance: float = 0.03
    #: How far back (seconds) the trend's extreme is looked for.
    trend_window: float = 2.0
    #: The change over the dynamic window (metres) that says the distance is still changing.
    trend_rate: float = 0.005
    #: How far (metres) the distance may go back and forth within the dynamic window and
    #: still be a trend, under the trend rule: the window's range of the distance less its
    #: net change. A shake or a saw stroke, the distance going up and down within the
    #: window, is Stable (the printed shake holds S while the hand shakes in the air);
    #: 0 turns the test off (every profile: a chop's strike is read as a shake too).
    #: Spec-notes "Back-and-forth distance".
    trend_reversal: float = 0.0
    #: Shaking (metres; 0 turns the test off, as in the thesis' rules): under the trend
    #: rule a distance that turns at least twice within ``oscillation_window`` seconds,
    #: each leg of its zigzag longer than this plus ``oscillation_noise`` times the noise
    #: term, is no trend: Stable. One turn (a chop's strike and back, a lift and a
    #: set-down) stays Getting close / Moving apart. Spec-notes "Shaking".
    trend_oscillation: float = 0.0
    oscillation_window: float = 1.0
    oscillation_noise: float = 1.0
    #: Seconds between the samples of the shaking test (a fixed time step keeps the
    #: test the same at every frame rate).
    oscillation_step: float = 0.05
    #: Key-frame graphs without a segment of class Hand (metres): two unlabelled segments
    #: that share at most one key frame are one renumbered track when the later one starts
    #: within this distance of where the earlier one was last seen (a hand moves 10-20 cm
    #: between MANIAC key frames). Spec-notes "Key-frame graphs".
    hand_join_distance: float = 0.15
    #: The calibrated prediction rule's similarity floor per class: this quantile of its
    #: held-out training recordings' similarity to it (below it the class is never named;
    #: a recording below every floor at the end is "unknown"). Lower: fewer "unknown"
    #: answers for recordings unlike the training ones, more wrong names for untrained
    #: actions (docs/experiments/calibrated-prediction.md, the floor quantile table).
    #: Spec-notes "Calibrated prediction".
    floor_quantile: float = 0.05
    #: Which similarity floors the calibrated rule fits: "own" (``floor_quantile`` of
    #: each class' own held-out recordings), "left-out" (fitted against classes left out
    #: of training) or "none" (never "unknown": every recording is named a trained class).
    #: Spec-notes "Calibrated prediction".
    similarity_floor: str = "own"

    def __post_init__(self) -> None:
        for name, choices in _CHOICES.items():
            value = getattr(self, name)
            if value not in choices:
                raise ParameterError(
                    f"parameter {name}: expected one of {', '.join(choices)}, got {value!r}"
                )
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _CHOICES:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"parameter {f.name}: expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f"parameter {f.name}: expected a finite number, got {value}")
        positive = ("neighbour_radius", "distance_threshold", "dynamic_window", "trend_distance",
                    "trend_window", "trend_rate", "oscillation_window", "oscillation_step")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ParameterError(
                    f"parameter {name}: expected a positive number, got {getattr(self, name)}"
                )
        if not 0 < self.cluster_cut_distance <= 1:
            raise ParameterError(
                f"parameter cluster_cut_distance: expected a distance in (0, 1], "
                f"got {self.cluster_cut_distance}"
            )
        if not 0 <= self.online_cluster_threshold <= 100:
            raise ParameterError(
                f"parameter online_cluster_threshold: expected a percentage in [0, 100], "
                f"got {self.online_cluster_threshold}"
            )
        for name in ("min_hold_frames", "prediction_min_candidates"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ParameterError(
                    f"parameter {name}: expected an integer >= 1, got {value!r}"
                )
        for name in ("hmm_resample_step", "hmm_emission_pseudocount", "hmm_prediction_window"):
            if getattr(self, name) <= 0:
                raise ParameterError(
                    f"parameter {name}: expected a positive number, got {getattr(self, name)}"
                )
        for name in ("ground_cluster_tolerance", "millimetre_magnitude", "episode_padding"):
            if getattr(self, name) <= 0:
                raise ParameterError(
                    f"parameter {name}: expected a positive number, got {getattr(self, name)}"
                )
        if not 0 <= self.floor_quantile < 1:
            raise ParameterError(
                f"parameter floor_quantile: expected a fraction in [0, 1), "
                f"got {self.floor_quantile}"
            )
        if not 0 <= self.ground_top_percentile <= 100:
            raise ParameterError(
                f"parameter ground_top_percentile: expected a percentage in [0, 100], "
                f"got {self.ground_top_percentile}"
            )
        for name in ("contact_tolerance", "movement_threshold", "inside_margin", "event_window",
                     "prediction_margin", "dynamic_settling", "trend_reversal", "trend_oscillation",
                     "oscillation_noise", "contact_release", "smoothing_time", "min_duration",
                     "noise_scale", "distance_noise_scale", "evidence_noise",
                     "noise_floor", "comotion_ratio", "approach_gap", "rest_window",
                     "departure_distance", "hold_slack", "reach_comotion", "stop_window",
                     "range_noise", "denoise_margin", "denoise_dropout_units",
                     "denoise_observed_weight", "denoise_vocabulary_ratio",
                     "denoise_keep_seen", "grammar_prior_weight"):
            if getattr(self, name) < 0:
                raise ParameterError(
                    f"parameter {name}: expected a number >= 0, got {getattr(self, name)}"
                )
        for name in ("movement_release", "distance_release"):
            if not 0 < getattr(self, name) <= 1:
                raise ParameterError(
                    f"parameter {name}: expected a fraction in (0, 1], got {getattr(self, name)}"
                )
        if self.noise_window <= 0:
            raise ParameterError(
                f"parameter noise_window: expected a positive number, got {self.noise_window}"
            )
        for name in ("episode_merge_gap", "episode_min_contact"):
            if getattr(self, name) < 0:
                raise ParameterError(
                    f"parameter {name}: expected a number >= 0, got {getattr(self, name)}"
                )
        if not 0 < self.denoise_cell_error < 1:
            raise ParameterError(
                f"parameter denoise_cell_error: expected a probability in (0, 1), "
                f"got {self.denoise_cell_error}"
            )
        if self.denoise_event_weight <= 0:
            raise ParameterError(
                f"parameter denoise_event_weight: expected a positive number, "
                f"got {self.denoise_event_weight}"
            )
        if self.hmm_dp_epsilon < 0:
            raise ParameterError(
                f"parameter hmm_dp_epsilon: expected a number >= 0, got {self.hmm_dp_epsilon}"
            )
        for name in ("hmm_velocity_bins", "hmm_location_bins"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ParameterError(
                    f"parameter {name}: expected an integer >= 1, got {getattr(self, name)!r}"
                )

    @property
    def robust(self) -> bool:
        """Whether any robust-relation rule is on (else relations are the thesis' rules)."""
        return (
            self.contact_release > 0 or self.movement_release < 1 or self.distance_release < 1
            or self.smoothing_time > 0 or self.min_duration > 0 or self.noise_scale > 0
            or self.comotion_ratio > 0 or self.dynamic_rule == "trend"
            or self.movement_measure != "displacement" or self.stop_window > 0
        )

    def duration_frames(self, fps: float) -> int:
        """The minimum duration in frames at ``fps`` (1 = off)."""
        return max(1, round(self.min_duration * fps))

    def rest_frames(self, fps: float) -> int:
        """The arrival/departure window in frames (at least 1, at most the dynamic window)."""
        return max(1, min(round(self.rest_window * fps), self.window_frames(fps)))

    def event_frames(self, fps: float) -> int:
        """The event window in frames (1 = off: every change opens a column)."""
        return max(1, round(self.event_window * fps))

    def settling_frames(self, fps: float) -> int:
        """The settling of an event's dynamic rows in frames (at least the event window)."""
        return max(self.event_frames(fps), round(self.dynamic_settling * fps))

    def stop_frames(self, fps: float) -> int:
        """The stop window in frames: 0 when off, else at least 1 and at most the dynamic
        window."""
        if self.stop_window <= 0:
            return 0
        return max(1, min(round(self.stop_window * fps), self.window_frames(fps)))

    def oscillation_samples(self, fps: float) -> tuple[int, int]:
        """The shaking test's samples at ``fps``: frames between two (about
        ``oscillation_step`` seconds, at least one) and how many steps back they reach
        (the ``oscillation_window``, at least two)."""
        step = max(1, round(self.oscillation_step * fps))
        return step, max(2, round(self.oscillation_window * fps / step))

    def trend_frames(self, fps: float) -> int:
        """The trend window in frames at ``fps`` (at least 1)."""
        return max(1, round(self.trend_window * fps))

    def window_frames(self, fps: float) -> int:
        """K, the dynamic window in frames for a recording at ``fps`` (at least 1)."""
        return max(1, round(self.dynamic_window * fps))

    def with_(self, **changes: Any) -> Params:
        """A copy with some fields changed; unknown names are an error, not ignored."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r}; expected one of {', '.join(sorted(known))}"
            )
        return replace(self, **changes)


#: The parameter profile of the simulated VR cube scenes (``esec.sim``, thesis ch. 5): the
#: thesis defaults except an event window of 0.25 s (the ideal matrices change several rows
#: in one column where a 30 fps extractor sees them frames apart), the box-gap distance
#: for Getting close / Moving apart (a lift off a large table is MA) and a 5-frame temporal
#: filter on each pair's triple (tracker noise; clean scenes give the same nearest class);
#: spec-notes "Simulator", "MAVRE profile".
MAVRE: Params = Params(event_window=0.25, dynamic_distance="gap", min_hold_frames=5)

#: The thesis' rules made robust to motion and tracker noise, the default profile of every
#: command (``--profile thesis`` is the literal printed rules), chosen on the README's 2 fps
#: hand-written recording, esec's simulator (clean and noisy) and real ZED camera takes at once
#: (spec-notes "Robust relations"): Inside only deeper than the contact tolerance (5 mm),
#: hysteresis of contact (+1 cm to let go), of "moves" and of
#: GC/MA/S (release at half the threshold); a 0.1 s minimum duration of every pair's triple;
#: the box-gap distance for GC/MA/S and a 0.25 s event window (as MAVRE) whose dynamic rows
#: settle over 0.6 s (the thesis' forward window, made causal); Around read as the lateral
#: space of the prose of §4.5; tolerances + 3 σ of
#: the measured noise, 0.1 s smoothing, and on boxes fitted to camera segments contact from
#: evidence (support, co-motion, or a hand that arrived and stays; held through a 12 cm slack
#: until it departs). Exact recordings keep the exact tests.
ROBUST: Params = Params(
    inside_margin=0.005,
    event_window=0.25,
    dynamic_settling=0.6,
    dynamic_distance="gap",
    dynamic_rule="trend",
    around="lateral",
    contact_release=0.01,
    movement_release=0.5,
    distance_release=0.5,
    smoothing_time=0.1,
    min_duration=0.1,
    noise_scale=3.0,
    comotion_ratio=0.5,
    hold_slack=0.12,
    reach_comotion=0.09,
    hand_support="at_rest",
    episode_merge_gap=1.5,
    movement_measure="range",
    stop_window=0.3,
    trend_oscillation=0.01,
)

#: The profile every command uses unless ``--profile`` names another: ``robust`` (on exact
#: recordings it keeps the exact tests, so the README's hand-written 2 fps put on top gives
#: the thesis' chain; spec-notes "Robust relations").
DEFAULT_PROFILE = "robust"

#: Named parameter sets, selectable with ``--profile``: ``thesis`` is every default (the
#: literal reproduction of the printed rules).
PROFILES: dict[str, Params] = {"thesis": Params(), "mavre": MAVRE, "robust": ROBUST}


def default_params() -> Params:
    """The parameters used wherever none are given: the default profile
    (:data:`DEFAULT_PROFILE`), the same in Python as on the command line. ``Params()`` is
    the thesis' literal rules (``--profile thesis``)."""
    return PROFILES[DEFAULT_PROFILE]


def changed_parameters(params: Params) -> dict[str, Any]:
    """Every parameter of ``params`` whose value differs from the default (``Params()``,
    the thesis' values), by name: what a report records beside the profile's name."""
    default = Params()
    return {f.name: getattr(params, f.name) for f in fields(Params)
            if getattr(params, f.name) != getattr(default, f.name)}
