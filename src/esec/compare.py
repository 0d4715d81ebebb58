"""Similarity of two event chains (thesis §4.7, eq. 3-5), in percent (0-100).

Two ways of pairing the columns (:data:`ALIGNMENTS`): ``"dtw"``, the default everywhere
(:data:`DEFAULT_ALIGNMENT`: :func:`similarity`, the classifiers and predictors, every
command's ``--alignment``), aligns them by dynamic time warping (:class:`PrefixAligner`);
``"position"`` is the thesis' measure, below. Every similarity here is on the thesis'
percent scale; the command line's ``--json`` gives it as a fraction.

By position, two chains are compared cell by cell after the shorter one is padded by
repeating its last column (thesis §4.7, text after eq. 3). For each fundamental-object
pair ``i`` and column ``j`` the three aspects give ``L1, L2, L3 ∈ {0, 1}`` (touch, static,
dynamic differ) and the compound difference ``d = sqrt(L1 + L2 + L3)`` (eq. 3); ``D`` is
the mean of ``d`` over the ``10 × k`` cells (eq. 4) and ``Sim = (1 − D) · 100`` (eq. 5).

As printed, ``d`` reaches ``√3`` and ``Sim`` can be negative; esec divides ``d`` by the
square root of the number of aspects compared (``√3`` for an ESEC, ``1`` for a SEC) so that
``Sim ∈ [0, 100]`` (``docs/spec-notes.md``, "Similarity normalisation").

One query against many chains is the hot path of recognition and prediction, so chains are
held in a :class:`ChainStack`: one ``(rows, width, n)`` int8 array in which every chain is
already padded by repeating its last column. With both sides padded that way, the columns
past ``k = max(n_a, n_b)`` repeat the difference of column ``k − 1``, so masking them out of
an all-width comparison gives exactly eq. 4.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cache
from typing import Final

import numpy as np
import numpy.typing as npt

from esec.chain import N_PAIRS, Chain, sec_from_chain
from esec.errors import ChainError

__all__ = [
    "ALIGNMENTS",
    "DEFAULT_ALIGNMENT",
    "ChainStack",
    "PrefixAligner",
    "aligned_similarity_to_many",
    "cells_similarity_to_many",
    "check_alignment",
    "column_d_from_cells",
    "compared_matrix",
    "similarity",
    "similarity_matrix",
    "similarity_to_many",
    "stack_from_chains",
]

Floats = npt.NDArray[np.float64]
Cells = npt.NDArray[np.int8]


def _prepare(chain: Chain, sec: bool) -> Cells:
    """The matrix that is compared: the ESEC itself, or the SEC (touch rows with SEC's own
    event columns, thesis §4.2 and §4.7) when ``sec``. A chain without measured static rows
    (kind ``sec+dsr``) gives its touch and dynamic rows (20): the normalised eq. 3 then
    divides by sqrt(2), the number of aspects compared."""
    if sec and not chain.sec:
        chain = sec_from_chain(chain)
    elif not sec and chain.sec:
        raise ChainError(f"chain {chain.name!r}: is a SEC; an ESEC comparison needs 30 rows")
    if chain.n_columns == 0:
        raise ChainError(f"chain {chain.name!r}: has no columns to compare")
    if not sec and not chain.static_rows:
        m = chain.matrix
        return np.concatenate((m[:N_PAIRS], m[2 * N_PAIRS:]), axis=0)
    return chain.matrix


def compared_matrix(chain: Chain, sec: bool = False) -> Cells:
    """The rows of ``chain`` that similarity compares (the SEC with ``sec``; touch and
    dynamic rows for a chain of kind ``sec+dsr``; else all 30)."""
    return _prepare(chain, sec)


def _pad_edge(matrix: Cells, width: int) -> Cells:
    """``matrix`` widened to ``width`` columns by repeating its last column (thesis §4.7)."""
    missing = width - matrix.shape[-1]
    if missing <= 0:
        return matrix
    tail = np.repeat(matrix[..., -1:], missing, axis=-1)
    return np.concatenate((matrix, tail), axis=-1)


@dataclass(frozen=True, eq=False)
class ChainStack:
    """Many chains as one padded array, for one-against-many similarity.

    ``cells`` has shape ``(rows, width, n)``: the chain axis is last so that comparing a
    query cell against all chains is one long contiguous vector operation (about twice as
    fast as chain-major order at 100 000 chains). ``cells[:, :lengths[i], i]`` is chain
    ``i``; its later columns repeat its last column. ``rows`` is 30 (ESEC) or 10 (SEC:
    touch rows with SEC columns).
    """

    cells: Cells
    lengths: npt.NDArray[np.intp]
    names: tuple[str, ...]
    sec: bool

    @property
    def size(self) -> int:
        return int(self.cells.shape[2])

    @property
    def width(self) -> int:
        return int(self.cells.shape[1])

    def matrix(self, i: int) -> Cells:
        """Chain ``i`` as a ``(rows, columns)`` matrix without its padding."""
        return self.cells[:, : self.lengths[i], i]


def stack_from_chains(chains: Sequence[Chain], sec: bool = False) -> ChainStack:
    """Pack ``chains`` (ESECs, or their SECs when ``sec``) into a :class:`ChainStack`."""
    if not chains:
        raise ChainError("no chains to compare against")
    mats = [_prepare(c, sec) for c in chains]
    if len({m.shape[0] for m in mats}) > 1:
        raise ChainError("cannot compare chains with and without static rows in one set")
    width = max(m.shape[1] for m in mats)
    cells = np.ascontiguousarray(np.stack([_pad_edge(m, width) for m in mats], axis=-1))
    cells = cells.astype(np.int8, copy=False)
    cells.setflags(write=False)
    lengths = np.array([m.shape[1] for m in mats], dtype=np.intp)
    lengths.setflags(write=False)
    return ChainStack(cells, lengths, tuple(c.name for c in chains), sec)


#: Chains per block: keeps the intermediates of one block in cache (measured best of
#: 512..8192 at 100 000 chains of 30 x 20 cells).
_BLOCK: Final = 2048
_ONE: Final = np.uint16(1)
#: Threads for one query against a large stack, and the stack size from which they pay.
_WORKERS: Final = max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                             else (os.cpu_count() or 1)))
_PARALLEL_MIN: Final = 4 * _BLOCK


@cache
def _decoder(n_aspects: int) -> Floats:
    """Sum of d over a column's pairs for every packed count word: d = sqrt(c / n_aspects),
    the normalised eq. 3 (exactly 1 when all aspects differ)."""
    words = np.arange(1 << 16)
    out = np.zeros(1 << 16, dtype=np.float64)
    for c in range(1, n_aspects + 1):
        out += math.sqrt(c / n_aspects) * ((words >> (4 * c)) & 15)
    out.setflags(write=False)
    return out


def _block_totals(
    q: Cells, block: Cells, k_cols: npt.NDArray[np.intp], n_aspects: int
) -> Floats:
    """Sum of d over the first ``k_cols`` columns (eq. 4) of one block of chains
    ``(rows, full, b)`` against the padded query ``(rows, full, 1)``."""
    # Columns at or past every chain's k are masked out: skip them.
    kmax = int(k_cols.max())
    if kmax < block.shape[1]:
        block, q = block[:, :kmax], q[:, :kmax]
    # L1 + L2 + L3 per pair and column (eq. 3): number of aspects that differ, one aspect
    # block of ten rows at a time (smaller temporaries than comparing all rows at once).
    count = np.not_equal(block[:N_PAIRS], q[:N_PAIRS]).view(np.uint8)
    if n_aspects > 1:
        differ = np.empty(count.shape, dtype=np.bool_)
        for k in range(1, n_aspects):
            rows = slice(k * N_PAIRS, (k + 1) * N_PAIRS)
            np.not_equal(block[rows], q[rows], out=differ)
            count += differ.view(np.uint8)
    count <<= 2
    # Per column, the number of pairs with c = 0..3 differing aspects, packed as 4-bit
    # fields of a uint16 (at most 10 pairs per field): exact integers.
    packed = np.left_shift(_ONE, count, dtype=np.uint16).sum(axis=0, dtype=np.uint16)
    # Masked columns become word 0, which decodes to d = 0.0 (adding 0.0 is exact), so
    # the mask costs one uint16 pass instead of a float64 one.
    packed *= np.arange(block.shape[1])[:, None] < k_cols[None, :]
    # Summed over columns in column order, as a whole-array axis-0 sum would be.
    out: Floats = _decoder(n_aspects).take(packed).sum(axis=0)
    return out


_POOLS: dict[int, ThreadPoolExecutor] = {}


def _pool() -> ThreadPoolExecutor:
    """The process's thread pool (numpy releases the GIL inside its loops, so blocks of
    chains run on all cores). One per process id: a pool inherited through ``fork`` has
    no threads in the child and would never run its work."""
    pid = os.getpid()
    pool = _POOLS.get(pid)
    if pool is None:
        pool = ThreadPoolExecutor(max_workers=_WORKERS, thread_name_prefix="esec-sim")
        _POOLS.clear()
        _POOLS[pid] = pool
    return pool


def _similarities(query: Cells, cells: Cells, lengths: npt.NDArray[np.intp]) -> Floats:
    """Eq. 3-5 for one ``(rows, n_q)`` query against ``(rows, width, m)`` padded cells.

    Works in blocks of chains that stay in cache; large stacks spread the blocks over the
    machine's cores (threads).
    """
    rows, width, m = cells.shape
    n_q = query.shape[1]
    full = max(width, n_q)
    q = _pad_edge(query, full)[:, :, None]
    # Columns past the stack's width repeat each chain's last column (already padded).
    cols = np.minimum(np.arange(full), width - 1) if full > width else None
    n_aspects = rows // N_PAIRS
    k_cols = np.maximum(lengths, n_q)
    total = np.empty(m, dtype=np.float64)

    def run(start: int) -> None:
        block = cells[:, :, start : start + _BLOCK]
        if cols is not None:
            block = block[:, cols]
        total[start : start + _BLOCK] = _block_totals(
            q, block, k_cols[start : start + _BLOCK], n_aspects
        )

    starts = range(0, m, _BLOCK)
    if _WORKERS > 1 and m >= _PARALLEL_MIN:
        list(_pool().map(run, starts))
    else:
        for start in starts:
            run(start)
    mean_d = total / (N_PAIRS * k_cols)
    return np.asarray((1.0 - mean_d) * 100.0, dtype=np.float64)


def column_d_from_cells(column: Cells, cells: Cells) -> Floats:
    """Sum over the ten pairs of the normalised compound difference d (eq. 3) between one
    query ``column (rows,)`` and one column of many chains ``cells (rows, m)``.

    The per-column term of eq. 4 exactly as :func:`similarity_to_many` computes it (same
    integer packing, same lookup table), so running sums of it reproduce that function's
    totals bit for bit; the online predictor (thesis §4.10) adds one column per event.
    """
    rows, m = cells.shape
    n_aspects = rows // N_PAIRS
    # Integer sums (exact in any order): few numpy calls, since m is often small here.
    differ = (cells != column[:, None]).reshape(n_aspects, N_PAIRS, m)
    count = differ.sum(axis=0, dtype=np.uint16)
    count <<= 2
    acc = np.left_shift(_ONE, count, dtype=np.uint16).sum(axis=0, dtype=np.uint16)
    out: Floats = _decoder(n_aspects).take(acc)
    return out


def _query_and_stack(query: Chain, chains: ChainStack | Sequence[Chain], sec: bool
                     ) -> tuple[ChainStack, Cells]:
    """The stack (built from ``chains`` unless it is one) and the query's compared matrix,
    refused when the two compare different rows."""
    stack = chains if isinstance(chains, ChainStack) else stack_from_chains(chains, sec)
    q = _prepare(query, stack.sec)
    if q.shape[0] != stack.cells.shape[0]:
        raise ChainError(f"chain {query.name!r}: kind {query.kind} compares {q.shape[0]} rows, "
                         f"the chains it is compared with {stack.cells.shape[0]}")
    return stack, q


def similarity_to_many(query: Chain, chains: ChainStack | Sequence[Chain],
                       sec: bool = False) -> Floats:
    """Similarity in percent of ``query`` to every chain (thesis §4.7, eq. 5).

    ``chains`` may be a prepared :class:`ChainStack` (its own ``sec`` flag then decides the
    variant) or a list of chains. Returns an array of ``len(chains)`` values in [0, 100].
    """
    stack, q = _query_and_stack(query, chains, sec)
    return _similarities(q, stack.cells, stack.lengths)


#: How columns of two chains are paired: ``position`` (thesis eq. 3-5: column j with
#: column j, the shorter chain padded by its last column) or ``dtw`` (the columns aligned by
#: dynamic time warping, so that an extra or a missing column shifts nothing after it;
#: ``docs/spec-notes.md``, "Aligned similarity").
ALIGNMENTS: Final = ("position", "dtw")

#: The column pairing used wherever none is named: in :func:`similarity`,
#: :func:`similarity_matrix`, the classifiers and predictors and every command
#: (``--alignment``), so that a similarity computed in Python is the one the command line
#: prints. The thesis' eq. 3-5 is ``alignment="position"``, which every reproduction of a
#: thesis figure passes by name (``docs/spec-notes.md``, "Aligned similarity").
DEFAULT_ALIGNMENT: Final = "dtw"


def check_alignment(alignment: object) -> str:
    """``alignment`` if it names a column pairing (:data:`ALIGNMENTS`), else a
    ParameterError."""
    from esec.errors import ParameterError

    if alignment not in ALIGNMENTS:
        raise ParameterError(
            f"alignment: expected one of {', '.join(ALIGNMENTS)}, got {alignment!r}"
        )
    return str(alignment)


class PrefixAligner:
    """Dynamic time warping of a growing query chain against every chain of a stack, one
    query column at a time (``docs/spec-notes.md``, "Aligned similarity").

    The cost of pairing query column i with stored column j is the mean over the ten pairs
    of the normalised d of eq. 3 (in [0, 1]). A warping path from (0, 0) pairs every column
    of both sides with at least one of the other, in order; it steps diagonally (weight 2)
    or along one side (weight 1), so every path to (i, j) weighs i + j + 2 and the weighted
    mean cost of the best path is the symmetric DTW distance (Sakoe and Chiba's symmetric
    form). ``Sim = (1 − D) · 100`` as in eq. 5: 100 for identical chains, in [0, 100].

    After each :meth:`push` the aligner gives, per stored chain, the similarity of the
    observed prefix to the stored chain's best-matching prefix (:attr:`prefix`, the end on
    the stored side is free: the observed action may not be finished) and to the whole
    stored chain (:attr:`whole`, both ends fixed: the finished chains' similarity).
    """

    def __init__(self, stack: ChainStack) -> None:
        self.stack = stack
        width = stack.width
        self._valid = np.arange(width)[:, None] < stack.lengths[None, :]
        self._last = (stack.lengths - 1).astype(np.intp)
        self._flat = stack.cells.reshape(stack.cells.shape[0], -1)
        self._row: Floats | None = None
        self.k = 0
        self.prefix: Floats = np.zeros(0)
        self.whole: Floats = np.zeros(0)

    def _advance(self, column: Cells, rows: slice | None = None) -> tuple[Floats, Floats]:
        """The DP row after ``column`` and its similarities per stored column (the state
        is not changed); ``rows``: compare only these rows of the column."""
        width, m = self.stack.width, self.stack.size
        flat = self._flat if rows is None else self._flat[rows]
        col = column if rows is None else column[rows]
        d = column_d_from_cells(col, flat).reshape(width, m) / N_PAIRS
        prev = self._row
        if prev is None:
            row = np.cumsum(d, axis=0) + d[:1]
        else:
            a = prev + d
            np.minimum(a[1:], prev[:-1] + 2.0 * d[1:], out=a[1:])
            row = a
            for j in range(1, width):
                np.minimum(row[j], row[j - 1] + d[j], out=row[j])
        norm = (self.k + 2 + np.arange(width, dtype=np.float64))[:, None]
        return row, np.where(self._valid, (1.0 - row / norm) * 100.0, -np.inf)

    def push(self, column: Cells) -> None:
        """Add the next observed column ``(rows,)``."""
        row, sims = self._advance(column)
        self._row = row
        self.k += 1
        self.prefix = np.asarray(sims.max(axis=0), dtype=np.float64)
        self.whole = np.asarray(sims[self._last, np.arange(self.stack.size)],
                                dtype=np.float64)

    def peek(self, column: Cells, rows: slice | None = None) -> Floats:
        """:attr:`prefix` as it would be after pushing ``column``, without pushing it (a
        provisional column: ``docs/spec-notes.md``, "The open column"); ``rows``: the
        column's cost counts only these rows (those known; d normalised by their
        aspects)."""
        return np.asarray(self._advance(column, rows)[1].max(axis=0), dtype=np.float64)


def aligned_similarity_to_many(query: Chain, chains: ChainStack | Sequence[Chain],
                               sec: bool = False) -> Floats:
    """Similarity in percent of ``query`` to every chain with the columns aligned by
    dynamic time warping (:class:`PrefixAligner`) instead of by position (eq. 3-5)."""
    stack, q = _query_and_stack(query, chains, sec)
    return _aligned(q, stack)


def _aligned(query: Cells, stack: ChainStack) -> Floats:
    """The whole-chain DTW similarity of one compared matrix ``(rows, n)`` to every chain
    of ``stack``."""
    aligner = PrefixAligner(stack)
    for c in range(query.shape[1]):
        aligner.push(query[:, c])
    return aligner.whole


def cells_similarity_to_many(query: Cells, stack: ChainStack,
                             alignment: str = DEFAULT_ALIGNMENT) -> Floats:
    """Similarity in percent of one compared matrix ``(rows, n)`` (the columns a stream
    has seen, as :func:`compared_matrix` gives them) to every chain of ``stack``, whole
    chains against whole chains under ``alignment``: what :func:`similarity_to_many` or
    :func:`aligned_similarity_to_many` give for the chain of those columns."""
    q = np.asarray(query, dtype=np.int8)
    if q.ndim != 2 or q.shape[0] != stack.cells.shape[0] or q.shape[1] == 0:
        raise ChainError(f"expected a ({stack.cells.shape[0]}, n >= 1) matrix of codes, "
                         f"got {q.shape}")
    if check_alignment(alignment) == "dtw":
        return _aligned(q, stack)
    return _similarities(q, stack.cells, stack.lengths)


def similarity(a: Chain, b: Chain, sec: bool = False,
               alignment: str = DEFAULT_ALIGNMENT) -> float:
    """Similarity in percent (0-100) of two chains: 100 for identical chains, 0 when every
    pair differs in every aspect at every column.

    ``alignment`` pairs the columns: ``"dtw"`` (the default, as on the command line: the
    columns aligned by dynamic time warping, :class:`PrefixAligner`) or ``"position"``
    (the thesis' §4.7, eq. 3-5, normalised d/√3: column j with column j, the shorter chain
    padded by its last column). With ``sec`` the SECs are compared: touch rows only, with
    SEC's own event columns.
    """
    check_alignment(alignment)
    mb = _prepare(b, sec)
    ma = _prepare(a, sec)
    if ma.shape[0] != mb.shape[0]:
        raise ChainError(f"chains {a.name!r} and {b.name!r}: kinds {a.kind} and {b.kind} "
                         "cannot be compared")
    lengths = np.array([mb.shape[1]], dtype=np.intp)
    if alignment == "dtw":
        stack = ChainStack(np.ascontiguousarray(mb[:, :, None]), lengths, (b.name,), sec)
        return float(_aligned(ma, stack)[0])
    return float(_similarities(ma, mb[:, :, None], lengths)[0])


def similarity_matrix(chains: Sequence[Chain] | ChainStack, sec: bool = False,
                      alignment: str = DEFAULT_ALIGNMENT) -> Floats:
    """All pairwise similarities in percent: an ``(n, n)`` symmetric array with 100 on the
    diagonal; ``alignment`` and ``sec`` as in :func:`similarity`."""
    check_alignment(alignment)
    stack = chains if isinstance(chains, ChainStack) else stack_from_chains(chains, sec)
    out = np.empty((stack.size, stack.size), dtype=np.float64)
    for i in range(stack.size):
        query = stack.matrix(i)
        out[i] = (_aligned(query, stack) if alignment == "dtw"
                  else _similarities(query, stack.cells, stack.lengths))
    # d is symmetric cell by cell (and the DTW path cost in both directions), so the two
    # triangles agree up to rounding; keep the matrix exactly symmetric regardless.
    out = np.minimum(out, out.T)
    np.fill_diagonal(out, 100.0)
    return out
