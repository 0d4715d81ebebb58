"""Recognition: nearest-neighbour query time against 1 000, 10 000 and 100 000 chains, and
the online predictor's cost per new column against 10 000 chains.

The training chains are the theoretical library's ESECs (package data, thesis Appendix /
ch. 3 actions) stretched to 10-30 columns by inserted noisy columns and with 2 % of their
cells changed (fixed seed), so that no two are equal and the figures do not move when the
simulator changes; the query is a 15-column noisy library chain. A query is
``ChainClassifier.classify`` (similarity to every chain, thesis §4.7 eq. 3-5, then the best
class); the predictor pushes the columns of a noisy (``low``) recording one by one
(``PredictionStream.push``, thesis §4.10). Usage:
``python benchmarks/bench_recognition.py [--sizes 1000 10000 100000]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from esec import compare as _sim
from esec.chain import Chain, chain_from_recording
from esec.learn.classify import ChainClassifier
from esec.learn.predict import PredictionStream
from esec.library import load_library
from esec.sim import simulate_action
from timing import best_of, latency_stats, print_table

__all__ = ["SIZES", "run", "workload"]

SIZES = (1000, 10000, 100000)


def _noisy(chain: Chain, length: int, rng: np.random.Generator) -> Chain:
    """``chain`` stretched to ``length`` columns by copies of its columns, each placed right
    after its original with a tenth of its cells changed (events a noisy extraction adds),
    then 2 % of all cells changed. Vectorised: building 100 000 chains takes seconds."""
    m0 = chain.matrix
    c = m0.shape[1]
    order = np.sort(np.concatenate([np.arange(c), rng.integers(0, c, max(0, length - c))]))
    m = m0[:, order]
    copies = np.ones(order.size, dtype=np.bool_)
    copies[np.searchsorted(order, np.arange(c))] = False  # the first of each run: original
    hit = (rng.random(m.shape) < 0.1) & copies[None, :]
    hit |= rng.random(m.shape) < 0.02
    m = np.where(hit, rng.integers(3, 21, m.shape), m).astype(m0.dtype)
    return Chain(m)


def _library(n: int, seed: int = 0) -> tuple[list[Chain], list[str]]:
    """``n`` training chains: the theoretical library's ESECs (package data, 35 actions,
    6 to 14 columns) made noisy and 10 to 30 columns long (fixed seed)."""
    lib = load_library()
    names = sorted(lib)
    rng = np.random.default_rng(seed)
    chains, labels = [], []
    for k in range(n):
        name = names[k % len(names)]
        chains.append(_noisy(lib[name].chain, int(rng.integers(10, 31)), rng))
        labels.append(name)
    return chains, labels


def _query(noise: str = "none") -> Chain:
    """The query: a noisy 15-column library push (``none``), or for the predictor the
    ESEC of a simulated noisy recording (``low``: many columns, as a stream gives them)."""
    if noise == "none":
        lib = load_library()
        name = "push" if "push" in lib else sorted(lib)[0]
        return _noisy(lib[name].chain, 15, np.random.default_rng(99))
    return chain_from_recording(simulate_action("push", 1, noise, index=7))


def workload(n: int = 100000) -> Callable[[], object]:
    """A callable running repeated queries against ``n`` chains (for profiling)."""
    chains, labels = _library(n)
    model = ChainClassifier(alignment="position").fit(chains, labels)
    q = _query()
    return lambda: [model.classify(q) for _ in range(10)]


def _predictor_ms(model: ChainClassifier, chain: Chain) -> dict[str, float]:
    predictor = PredictionStream(model)
    times = []
    for c in range(chain.n_columns):
        t0 = time.perf_counter()
        predictor.push(chain.matrix[:, c], chain.frames[c])
        times.append(time.perf_counter() - t0)
    return {**latency_stats(times), "columns": float(chain.n_columns)}


def run(sizes: tuple[int, ...] = SIZES, repeat: int = 15) -> dict[str, Any]:
    """``{"nn_query_ms": {n: median}, "nn_query_p99_ms": {...}, "predictor": {...}}``."""
    chains, labels = _library(max(sizes))
    query = _query()
    out: dict[str, Any] = {"nn_query_ms": {}, "nn_query_p99_ms": {}, "widths": {}}
    for n in sizes:
        model = ChainClassifier(alignment="position").fit(chains[:n], labels[:n])
        median, times = best_of(lambda m=model: m.classify(query), repeat)
        out["nn_query_ms"][str(n)] = 1000.0 * median
        out["nn_query_p99_ms"][str(n)] = float(np.percentile(times, 99) * 1000.0)
        out["widths"][str(n)] = model.stack_.width
        if n == 10000:
            out["predictor"] = _predictor_ms(model, _query("low"))
        threads_from = getattr(_sim, "_PARALLEL_MIN", None)  # absent in older versions
        if threads_from is not None and n == max(sizes) and n >= 2 * threads_from:
            # The same query with the kernel's thread pool disabled: the one-core figure.
            saved = _sim._PARALLEL_MIN
            _sim._PARALLEL_MIN = n + 1  # type: ignore[misc]
            try:
                one, _ = best_of(lambda m=model: m.classify(query), max(3, repeat // 3))
            finally:
                _sim._PARALLEL_MIN = saved  # type: ignore[misc]
            out["nn_query_one_thread_ms"] = {str(n): 1000.0 * one}
    if "predictor" not in out:
        model = ChainClassifier(alignment="position").fit(chains[:10000], labels[:10000])
        out["predictor"] = _predictor_ms(model, _query("low"))
    out["query_columns"] = query.n_columns
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    args = parser.parse_args()
    r = run(tuple(args.sizes))
    print(f"nearest-neighbour query ({r['query_columns']} columns)")
    print_table(
        ["chains", "width", "median ms", "p99 ms"],
        [[n, r["widths"][n], f"{ms:.2f}", f"{r['nn_query_p99_ms'][n]:.2f}"]
         for n, ms in r["nn_query_ms"].items()],
    )
    for n, ms in r.get("nn_query_one_thread_ms", {}).items():
        print(f"{n} chains on one thread: {ms:.2f} ms")
    p = r["predictor"]
    print(f"\nonline predictor against 10000 chains, {int(p['columns'])} columns: "
          f"median {p['median_ms']:.3f} ms/column, p99 {p['p99_ms']:.3f} ms")


if __name__ == "__main__":
    main()
