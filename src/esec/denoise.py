"""Noise detection and correction of extracted chains by the grammar (thesis §4.6,
Appendix A), one whole event (column) at a time.

The thesis' detector flags a cell whose transition the grammar does not allow and replaces
it by the most probable legal one. On extracted chains most false events are short
insertions: a contact that flickers, an object missed for a frame, a static relation that
jitters between two symbols. Replacing single cells turns such an event into another
false event; esec therefore decides per event: an observed column is either a true event
or noise, in which case it is replaced as a whole by the event before it (the chain then
simply does not have it). The grammar (learned from the training fold's chains with the
library as prior, :func:`esec.grammar.learned_grammar`) says which: with ``L(a -> b)`` the
log-probability of column ``b`` after column ``a`` (the sum over the 30 rows of their
aspect's PCFG log-probabilities) and a noise model in which each observed cell is wrong for
one unit of duration with probability ``cell_error`` (``Params.denoise_cell_error``), keeping column
``c`` after the accepted column ``a`` scores ``L(a -> c)`` counted relative to staying
(each changed row adds ``log P(b | a) - log P(a | a)``, unchanged rows add nothing) and
the chain goes on from ``c``; rejecting it scores ``d(a, c) · w_c · log(cell_error)`` and
the chain goes on from ``a`` (a rejected column is no event, so no transition). Never
rejected is a column whose rejection would bring a U where it has none (a pair already seen
would become unknown again) or that other training recordings make (``keep_seen``,
``Params.denoise_keep_seen``: an event of another recording is no blip of this one;
:func:`_may_reject`). A column is
rejected only when rejecting beats keeping by at least ``margin`` nats
(``Params.denoise_margin``): the conservative rule, so that a real but rare event the
grammar merely doubts is left alone. ``d`` is
the number of cells that differ, ``w_c`` the column's duration in units of
``event_seconds`` (``Params.denoise_event_seconds``; at least one; in frames when the frame
rate is not given; ``Params.denoise_event_weight`` per column in a key-frame chain or a
chain numbered by event, whose columns carry no duration). A long column is therefore kept
unless the grammar finds it far less probable than that many wrong cells.

Before the decoding, a tracker drop-out (a pair (A, A, A) for a short while between two
sightings of its objects in the same relations) takes the pair's triple of before
(:func:`_repair_dropouts`, ``dropout_units``; offline only), and a pair whose touch, static
and dynamic cells break eq. 13 (rule type 3) takes the triple of a neighbouring column that
keeps it, preferring the one with the same static relation (:func:`_repair_pairs`):
cell-level corrections, since such a column is no event of any noise-free chain.
Then a column one cell from a column the training chains make far more often (the event
vocabulary, :attr:`Grammar.columns_`) is replaced by it as a whole
(:func:`_vocabulary_fix`, ``vocabulary_ratio``).

- ``greedy`` — left to right, each column decided against the last accepted one, looking
  one column ahead offline (the transition out of the column counts too); causally, on a
  stream (:class:`CausalDenoiser`), the column's duration is not known yet: it counts
  ``event_weight`` units, and a broken pair can only take the triple of the column before.
- ``viterbi`` — the most probable set of accepted columns of the whole chain (dynamic
  programming over "the last accepted column", window of ``_WINDOW`` columns).

Detection (:func:`detect_cells`, thesis rule types 2 and 3) flags the cells whose
transition the grammar never makes or that break eq. 13; it is reported beside the
corrections (``esec noise``). ``docs/spec-notes.md``, "Denoising".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
import numpy.typing as npt

from esec.chain import N_PAIRS, N_ROWS, Chain, dedupe_columns
from esec.errors import ChainError, ParameterError
from esec.grammar import Grammar
from esec.symbols import Symbol

__all__ = [
    "DENOISERS",
    "CausalDenoiser",
    "Correction",
    "Denoised",
    "check_denoiser",
    "denoise_chain",
    "detect_cells",
]

DenoiseMethod = Literal["none", "greedy", "viterbi"]
DENOISERS: Final[tuple[str, ...]] = ("none", "greedy", "viterbi")

_U, _A, _X = int(Symbol.U), int(Symbol.A), int(Symbol.X)
_N, _T = int(Symbol.N), int(Symbol.T)
_T_DYN: Final = (int(Symbol.HT), int(Symbol.MT), int(Symbol.FMT))
_N_DYN: Final = (int(Symbol.MA), int(Symbol.GC), int(Symbol.S), int(Symbol.Q))
_T_STATIC: Final = tuple(int(s) for s in (Symbol.To, Symbol.Bo, Symbol.ArT, Symbol.In, Symbol.Sa))
_N_STATIC: Final = tuple(
    int(s) for s in (Symbol.O, Symbol.Ab, Symbol.Be, Symbol.Ar, Symbol.In, Symbol.Sa)
)




@dataclass(frozen=True)
class Correction:
    """One changed cell (0-based row and column of the input chain)."""

    row: int
    column: int
    before: Symbol
    after: Symbol


@dataclass(frozen=True, eq=False)
class Denoised:
    """The corrected chain (repeated columns merged), the cells flagged as noise in the
    input (``detected``, (row, column) pairs) and the cells changed."""

    chain: Chain
    detected: tuple[tuple[int, int], ...]
    corrections: tuple[Correction, ...]


def check_denoiser(method: str) -> DenoiseMethod:
    """``method`` if it names a denoiser, else a :class:`ParameterError` saying which do."""
    if method not in DENOISERS:
        raise ParameterError(f"denoise: expected one of {', '.join(DENOISERS)}, got {method!r}")
    return method  # type: ignore[return-value]


def _aspect_counts(grammar: Grammar) -> npt.NDArray[np.int64]:
    grammar._require_fit()
    return np.asarray(grammar.counts_by_aspect_, dtype=np.int64)


def _pair_rows(p: int) -> list[int]:
    return [p, p + N_PAIRS, p + 2 * N_PAIRS]


def _column_flags(
    col: npt.NDArray[np.intp], prev: npt.NDArray[np.intp] | None, counts: npt.NDArray[np.int64]
) -> npt.NDArray[np.bool_]:
    """(30,) cells of one observed column that the grammar flags: a transition from the
    previous observed column that its aspect never makes (rule type 2), or a break of the
    column consistency rules (rule type 3: eq. 13 and §4.5). U cells are never flagged."""
    flags = np.zeros(N_ROWS, dtype=bool)
    if prev is not None:
        aspect = np.arange(N_ROWS) // N_PAIRS
        flags |= counts[aspect, prev, col] == 0
    for p in range(N_PAIRS):
        rows = _pair_rows(p)
        t, s, d = (int(v) for v in col[rows])
        shared = [v for v in (t, s, d) if v in (_U, _A, _X)]
        if shared and not (t == s == d):
            flags[rows] = True
            continue
        if t == _T:
            flags[rows[1]] |= s not in _T_STATIC
            flags[rows[2]] |= d not in _T_DYN
        elif t == _N:
            flags[rows[1]] |= s not in _N_STATIC
            flags[rows[2]] |= d not in _N_DYN
    flags &= col != _U
    return flags


def _pair_ok(t: int, s: int, d: int) -> bool:
    """Whether one pair's touch, static and dynamic cells keep eq. 13 (rule type 3)."""
    shared = [v for v in (t, s, d) if v in (_U, _A, _X)]
    if shared:
        return t == s == d
    if t == _T:
        return s in _T_STATIC and d in _T_DYN
    if t == _N:
        return s in _N_STATIC and d in _N_DYN
    return True


def _repair_pairs(m: npt.NDArray[np.intp], look_ahead: bool = True) -> npt.NDArray[np.intp]:
    """``m`` with every pair that breaks eq. 13 (rule type 3) replaced by the pair's
    triple (touch, static, dynamic) of a neighbouring column that keeps eq. 13: the one,
    before or after (``look_ahead``), whose static relation is the observed one, else the
    one before, else the one after. The static relation is the instantaneous one; touch
    (held by contact hysteresis) and the dynamic relation (a window of motion) lag
    behind it, so a pair that still touches while its static relation says the objects
    are apart has been released (spec-notes "Denoising"). A pair no neighbour repairs is
    left as it is."""
    out = m.copy()
    n = m.shape[1]
    for c in range(n):
        for p in range(N_PAIRS):
            rows = _pair_rows(p)
            obs = out[rows, c]
            if _pair_ok(*(int(v) for v in obs)):
                continue
            sides = [out[rows, c - 1]] if c else []
            if look_ahead and c + 1 < n:
                sides.append(m[rows, c + 1])
            # U is never produced where the observation has none.
            ok = [q for q in sides if _pair_ok(*(int(v) for v in q))
                  and not np.any((q == _U) & (obs != _U))]
            same = [q for q in ok if q[1] == obs[1]]
            pick = same[0] if same else (ok[0] if ok else None)
            if pick is not None:
                out[rows, c] = pick
    return out


def _repair_dropouts(m: npt.NDArray[np.intp], w: npt.NDArray[np.float64],
                     max_units: float) -> npt.NDArray[np.intp]:
    """``m`` with every tracker drop-out undone: a run of columns in which a pair is
    (A, A, A) — an object not seen — that lasts at most ``max_units`` units of duration
    ``w`` and is preceded and followed by the pair present (no A, X or U; the run neither
    starts nor ends the chain) with the same triple on both sides takes that triple.
    Objects do not vanish and come back within a moment in a manipulation (they leave, A,
    or are destroyed, X, for good); a short A run between two sightings of the same
    relations is the tracker losing them, and the relations held through it. Where the
    relations after differ from those before, the pair changed while unseen and the run
    is left as observed (spec-notes "Denoising", "Tracker drop-outs are undone"). 0: off."""
    out = m.copy()
    n = m.shape[1]
    if max_units <= 0 or n < 3:
        return out
    absent = np.zeros((N_PAIRS, n), dtype=bool)
    present = np.zeros((N_PAIRS, n), dtype=bool)
    for p in range(N_PAIRS):
        trip = m[_pair_rows(p)]
        absent[p] = np.all(trip == _A, axis=0)
        present[p] = ~np.any(np.isin(trip, (_A, _X, _U)), axis=0)
    for p in range(N_PAIRS):
        rows = _pair_rows(p)
        c = 1
        while c < n:
            if not (absent[p, c] and present[p, c - 1]):
                c += 1
                continue
            e = c
            while e < n and absent[p, e]:
                e += 1
            # Undone only where the pair is seen in the same relations on both sides: a
            # pair whose relations differ after the drop-out changed while unseen, at a
            # time the chain cannot tell, and its A column is what was observed of that.
            if (e < n and present[p, e] and float(w[c:e].sum()) <= max_units
                    and np.array_equal(m[rows, c - 1], m[rows, e])):
                at = np.ix_(np.asarray(rows, dtype=np.intp), np.arange(c, e))
                out[at] = m[rows, c - 1][:, None]
            c = e
    return out


def _vocabulary_fix(m: npt.NDArray[np.intp], w: npt.NDArray[np.float64], grammar: Grammar,
                    log_ratio: float) -> npt.NDArray[np.intp]:
    """``m`` with every column replaced as a whole by a column of the grammar's event
    vocabulary (the training chains' columns, :attr:`Grammar.columns_`) that is one cell
    away, whose differing cell holds the value of the column before or after (the
    relation changed one event early or late) and that introduces no U, when the training
    chains make it so much more often that ``log(count(y) / (count(x) + 1))`` reaches
    ``log_ratio`` (> 0; 0 switches the correction off) per unit of the column's duration
    ``w`` (a long column needs more evidence). Of several such columns the most frequent
    is taken. Decided on the observed neighbours (no cascade)."""
    vocab = grammar.columns_.astype(np.intp)
    counts = grammar.column_counts_.astype(np.float64)
    n = m.shape[1]
    out = m.copy()
    if vocab.shape[1] == 0 or log_ratio <= 0:
        return out
    for c in range(n):
        col = m[:, c:c + 1]
        diff = vocab != col
        one = np.count_nonzero(diff, axis=0) == 1
        if not one.any():
            continue
        prev = m[:, c - 1:c] if c else col
        nxt = m[:, c + 1:c + 2] if c + 1 < n else col
        from_neighbour = ~diff | (vocab == prev) | (vocab == nxt)
        no_new_u = ~(diff & (vocab == _U))
        ok = one & np.all(from_neighbour & no_new_u, axis=0)
        if not ok.any():
            continue
        exact = np.flatnonzero(~np.any(diff, axis=0))
        own = float(counts[exact[0]]) if exact.size else 0.0
        cand = np.flatnonzero(ok)
        j = int(cand[np.argmax(counts[cand])])
        if np.log(counts[j] / (own + 1.0)) >= log_ratio * float(w[c]):
            out[:, c] = vocab[:, j]
    return out


def detect_cells(chain: Chain, grammar: Grammar) -> list[tuple[int, int]]:
    """Cells whose transition from the previous column the grammar does not allow (rule
    type 2, per aspect) or that break the column consistency rules (rule type 3)."""
    m = _checked(chain)
    counts = _aspect_counts(grammar)
    found: list[tuple[int, int]] = []
    for c in range(m.shape[1]):
        flags = _column_flags(m[:, c], m[:, c - 1] if c else None, counts)
        found.extend((int(r), c) for r in np.flatnonzero(flags))
    return sorted(found)


def _checked(chain: Chain) -> npt.NDArray[np.intp]:
    if chain.sec or chain.matrix.shape[0] != N_ROWS:
        raise ChainError(f"chain {chain.name!r}: denoising needs a 30-row ESEC")
    return chain.matrix.astype(np.intp)


# Event-level decoding -------------------------------------------------------------------

#: Columns the Viterbi decoder looks back for the last accepted one (a noise run longer
#: than this is kept: it is no short insertion).
_WINDOW: Final = 64


def _weights(chain: Chain, n_frames: int | None, event_weight: float,
             fps: float | None = None, event_seconds: float = 0.5
             ) -> npt.NDArray[np.float64]:
    """Duration in frames of every column (the last: until ``n_frames``, else the median);
    ``event_weight`` per column where the columns carry no duration: a key-frame chain
    (kind ``sec+dsr``) or a chain numbered by event (frames 0, 1, 2, ... and no length)."""
    n = chain.n_columns
    if not chain.static_rows or n == 0:
        return np.full(n, event_weight)
    f = np.asarray(chain.frames, dtype=np.float64)
    gaps = np.diff(f)
    if n_frames is None and np.all(gaps == 1):
        return np.full(n, event_weight)
    end = (float(n_frames) - f[-1]) if n_frames is not None and n_frames > f[-1] else (
        float(np.median(gaps)) if gaps.size else 1.0)
    dur = np.concatenate((gaps, [end]))
    if fps is not None:
        dur = dur / (event_seconds * fps)
    return np.maximum(dur, 1.0)


class _Scorer:
    """Column transition log-probabilities ``L(a -> b)`` under a grammar."""

    def __init__(self, grammar: Grammar) -> None:
        grammar._require_fit()
        self.lp = grammar.log_probabilities_
        self.aspect = (np.arange(N_ROWS) // N_PAIRS).astype(np.intp)
        # Relative to staying: a row that does not change costs nothing, a change costs
        # log P(b | a) - log P(a | a) (events are changes; the unchanged rows are no news).
        diag = np.diagonal(self.lp, axis1=1, axis2=2)[:, :, None]
        self.lp = self.lp - diag

    def step(self, a: npt.NDArray[np.intp], b: npt.NDArray[np.intp]) -> npt.NDArray[np.float64]:
        """``L(a[:, k] -> b[:, k])`` for columns given as ``(30, k)`` arrays (broadcast)."""
        out: npt.NDArray[np.float64] = self.lp[self.aspect[:, None], a, b].sum(axis=0)
        return out


def _check_margin(margin: float) -> None:
    if not (margin >= 0 and np.isfinite(margin)):
        raise ParameterError(f"denoise margin: expected a number >= 0, got {margin}")


def _check_keep_seen(keep_seen: int) -> None:
    if keep_seen < 0:
        raise ParameterError(f"denoise keep seen: expected a count >= 0, got {keep_seen}")


def _reject_cost(d: npt.ArrayLike, w: float, cell_error: float) -> npt.NDArray[np.float64]:
    return np.asarray(d, dtype=np.float64) * w * float(np.log(cell_error))


def _brings_u(kept: npt.NDArray[np.intp], obs: npt.NDArray[np.intp]) -> npt.NDArray[np.bool_]:
    """Per kept column ``kept (rows, k)``: whether rejecting the observed column ``obs
    (rows, 1)`` in its favour would bring a U where the observation has none."""
    out: npt.NDArray[np.bool_] = np.any((kept == _U) & (obs != _U), axis=0)
    return out


def _may_reject(kept: npt.NDArray[np.intp], obs: npt.NDArray[np.intp], seen: bool) -> bool:
    """Whether observed column ``obs (rows, 1)`` may be rejected in favour of the kept
    column ``kept (rows, 1)``: not when that would bring a U where the observation has
    none (:func:`_brings_u`: a pair whose objects are known does not become unknown again;
    the kept column is from before they were seen), nor when the column is an event other
    training recordings make (``seen``, :func:`_seen_columns`): the decoder's evidence,
    the row grammar, cannot tell a rare true event from a blip, and noise of one recording
    is not another's event."""
    return not seen and not bool(_brings_u(kept, obs)[0])


def _seen_columns(m: npt.NDArray[np.intp], grammar: Grammar, min_seen: int,
                  own: npt.NDArray[np.intp] | None = None) -> npt.NDArray[np.bool_]:
    """(n,) whether each column of ``m`` is held by at least ``min_seen`` columns of the
    grammar's training chains (0: none is), not counting the columns of ``own`` (the chain
    itself, when it is one of the grammar's training chains)."""
    n = m.shape[1]
    if min_seen <= 0 or n == 0:
        return np.zeros(n, dtype=bool)
    vocab = grammar.columns_.astype(np.intp)
    counts = grammar.column_counts_.astype(np.int64)
    out = np.zeros(n, dtype=bool)
    for c in range(n):
        hit = np.flatnonzero(np.all(vocab == m[:, c:c + 1], axis=0))
        k = int(counts[hit[0]]) if hit.size else 0
        if own is not None:
            k -= int(np.count_nonzero(np.all(own == m[:, c:c + 1], axis=0)))
        out[c] = k >= min_seen
    return out


def _greedy(m: npt.NDArray[np.intp], w: npt.NDArray[np.float64], sc: _Scorer,
            cell_error: float, look_ahead: bool = True, margin: float = 0.0,
            seen: npt.NDArray[np.bool_] | None = None) -> npt.NDArray[np.intp]:
    """Index of the accepted column each observed column becomes (itself when kept);
    a column :func:`_may_reject` forbids is kept."""
    n = m.shape[1]
    src = np.arange(n)
    last = 0
    for c in range(1, n):
        a, obs = m[:, last:last + 1], m[:, c:c + 1]
        if not _may_reject(a, obs, seen[c] if seen is not None else False):
            last = c
            continue
        keep = float(sc.step(a, obs)[0])
        reject = float(_reject_cost(
            np.count_nonzero(a != obs), float(w[c]), cell_error))
        if look_ahead and c + 1 < n:
            nxt = m[:, c + 1:c + 2]
            keep += float(sc.step(obs, nxt)[0])
            reject += float(sc.step(a, nxt)[0])
        if keep + margin >= reject:
            last = c
        src[c] = last
    return src


def _viterbi(m: npt.NDArray[np.intp], w: npt.NDArray[np.float64], sc: _Scorer,
             cell_error: float, margin: float = 0.0,
             seen: npt.NDArray[np.bool_] | None = None) -> npt.NDArray[np.intp]:
    """The most probable set of accepted columns: state = the last accepted column; a
    rejection :func:`_may_reject` forbids ends the state."""
    n = m.shape[1]
    best = np.full(n, -np.inf)
    best[0] = 0.0
    back = np.zeros(n, dtype=np.intp)
    for c in range(1, n):
        lo = max(0, c - _WINDOW)
        js = np.arange(lo, c)
        cand = best[js] + sc.step(m[:, js], m[:, c:c + 1])
        k = int(np.argmax(cand))
        back[c] = js[k]
        d = np.count_nonzero(m[:, js] != m[:, c:c + 1], axis=0)
        best[js] += _reject_cost(d, float(w[c]), cell_error) - margin
        if seen is not None and seen[c]:
            best[js] = -np.inf
        else:
            best[js[_brings_u(m[:, js], m[:, c:c + 1])]] = -np.inf
        best[c] = cand[k]
        if lo > 0:
            best[lo - 1] = -np.inf
    accepted = [int(np.argmax(best))]
    while accepted[-1] != 0:
        accepted.append(int(back[accepted[-1]]))
    acc = np.array(sorted(accepted), dtype=np.intp)
    out: npt.NDArray[np.intp] = acc[np.searchsorted(acc, np.arange(n), side="right") - 1]
    return out


def denoise_chain(
    chain: Chain, grammar: Grammar, method: DenoiseMethod = "greedy",
    cell_error: float = 0.05, n_frames: int | None = None, event_weight: float = 4.0,
    margin: float = 0.0, fps: float | None = None, event_seconds: float = 0.5,
    vocabulary_ratio: float = 0.0, dropout_units: float = 0.0, keep_seen: int = 0,
    in_grammar: bool = False,
) -> Denoised:
    """Detect and correct false events of an extracted ESEC (offline). ``method`` is
    ``none``, ``greedy`` or ``viterbi`` (module docstring); ``n_frames`` is the length of
    the recording (the last column's duration); ``margin`` the log-odds by which rejecting
    a column must beat keeping it; ``vocabulary_ratio`` the log-ratio per unit of duration
    by which a column of the event vocabulary must outnumber the observed one to replace
    it (:func:`_vocabulary_fix`; 0: never); ``dropout_units`` the longest tracker
    drop-out, in units of duration, that is undone (:func:`_repair_dropouts`; 0: none);
    ``keep_seen``: the decoder keeps a column that at least this many columns of the
    grammar's training chains hold (:func:`_may_reject`; 0: off), not counting the chain's
    own columns when it is one of them (``in_grammar``)."""
    check_denoiser(method)
    _check_margin(margin)
    if not 0 < cell_error < 1:
        raise ParameterError(f"denoise cell error: expected a number in (0, 1), got {cell_error}")
    if not (dropout_units >= 0 and np.isfinite(dropout_units)):
        raise ParameterError(
            f"denoise drop-out units: expected a number >= 0, got {dropout_units}")
    if not (vocabulary_ratio >= 0 and np.isfinite(vocabulary_ratio)):
        raise ParameterError(
            f"denoise vocabulary ratio: expected a number >= 0, got {vocabulary_ratio}")
    m = _checked(chain)
    detected = tuple(detect_cells(chain, grammar)) if chain.n_columns else ()
    if method == "none" or chain.n_columns == 0:
        return Denoised(chain, detected, ())
    w = _weights(chain, n_frames, event_weight, fps, event_seconds)
    sc = _Scorer(grammar)
    observed = m
    m = _vocabulary_fix(_repair_pairs(_repair_dropouts(m, w, dropout_units)), w, grammar,
                        vocabulary_ratio)
    _check_keep_seen(keep_seen)
    seen = _seen_columns(m, grammar, keep_seen, observed if in_grammar else None)
    src = (_greedy(m, w, sc, cell_error, margin=margin, seen=seen) if method == "greedy"
           else _viterbi(m, w, sc, cell_error, margin, seen=seen))
    out = m[:, src]
    changed = np.argwhere(out != observed)
    corrections = tuple(
        Correction(int(r), int(c), Symbol(int(observed[r, c])), Symbol(int(out[r, c])))
        for r, c in changed
    )
    keep = dedupe_columns(out.astype(np.int8))
    fixed = Chain(
        out[:, keep].astype(np.int8),
        tuple(chain.frames[i] for i in keep),
        tuple(chain.accepted_frames[i] for i in keep),
        chain.roles,
        chain.name,
        static_rows=chain.static_rows,
    )
    return Denoised(fixed, detected, corrections)


class CausalDenoiser:
    """Streaming correction: :meth:`push` one observed column, get the corrected column
    (or ``None`` when the column is rejected as noise or repeats the last one). Both
    methods decide each column against the last accepted one without looking ahead (a
    stream does not know the future, nor how long the column will last: it counts for
    ``event_weight`` frames, as a column without duration does offline); a column the
    decoder may not reject offline (:func:`_may_reject`, ``keep_seen``) is kept."""

    def __init__(self, grammar: Grammar, method: DenoiseMethod = "greedy",
                 cell_error: float = 0.05, event_weight: float = 4.0,
                 margin: float = 0.0, keep_seen: int = 0) -> None:
        check_denoiser(method)
        _check_margin(margin)
        _check_keep_seen(keep_seen)
        self.margin = float(margin)
        self.keep_seen = int(keep_seen)
        self.grammar = grammar
        if not 0 < cell_error < 1:
            raise ParameterError(
                f"denoise cell error: expected a number in (0, 1), got {cell_error}")
        self.method = method
        self.cell_error = cell_error
        self.event_weight = float(event_weight)
        self.scorer = _Scorer(grammar)
        self._last: npt.NDArray[np.intp] | None = None

    def push(self, column: Sequence[int] | npt.NDArray[np.integer]) -> npt.NDArray[np.int8] | None:
        col = np.asarray(column, dtype=np.intp)
        if col.shape != (N_ROWS,):
            raise ChainError(f"denoiser: expected a column of {N_ROWS} codes, got {col.shape}")
        if self.method != "none" and self._last is not None:
            col = _repair_pairs(np.stack((self._last, col), axis=1), look_ahead=False)[:, 1]
        if self._last is not None and np.array_equal(col, self._last):
            return None
        if self.method != "none" and self._last is not None:
            both = np.stack((self._last, col), axis=1)
            # Only the new column can be rejected: only it is looked up.
            seen = np.r_[False, _seen_columns(col[:, None], self.grammar, self.keep_seen)]
            src = _greedy(both, np.full(2, self.event_weight), self.scorer, self.cell_error,
                          look_ahead=False, margin=self.margin, seen=seen)
            if src[1] == 0:
                return None
        self._last = col
        return col.astype(np.int8)
