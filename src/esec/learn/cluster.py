"""Clustering of actions by chain similarity.

* Hierarchical clustering (thesis §4.8, §5.2, Fig. 6): complete linkage on the distance
  ``1 − Sim/100`` (eq. 5), the tree cut at ``Params.cluster_cut_distance`` (0.5): actions
  join one cluster when their distance is *below* the cut.
* Online threshold clustering (thesis ch. 2 §III-E, pseudocode Fig. 7): chains arrive one
  at a time; each joins the cluster holding its most similar member when that similarity
  is above ``Params.online_cluster_threshold`` (ε), else it opens a new cluster.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from esec.chain import Chain
from esec.compare import similarity_matrix, similarity_to_many, stack_from_chains
from esec.errors import ChainError
from esec.params import Params, default_params
from esec.report.figures import save_figure

__all__ = [
    "Clustering",
    "OnlineClustering",
    "clustering_from_chains",
    "clustering_from_similarity",
    "majority_labels",
    "online_clustering_from_chains",
    "plot_dendrograms",
]

Floats = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Clustering:
    """Complete-linkage clustering of named chains.

    ``labels[i]`` is the cluster (numbered from 1 in order of first member) of
    ``names[i]``; ``linkage`` is scipy's ``(n − 1, 4)`` linkage matrix.
    """

    names: tuple[str, ...]
    similarity: Floats
    linkage: Floats
    labels: tuple[int, ...]
    cut: float
    sec: bool

    def clusters(self) -> list[tuple[str, ...]]:
        """Members of each cluster, in label order."""
        out: dict[int, list[str]] = {}
        for name, label in zip(self.names, self.labels, strict=True):
            out.setdefault(label, []).append(name)
        return [tuple(out[k]) for k in sorted(out)]

    def zero_distance_pairs(self) -> list[tuple[str, str]]:
        """Pairs of different actions with similarity 100 (not separable; thesis §5.2)."""
        i, j = np.nonzero(np.triu(self.similarity >= 100.0, k=1))
        return [(self.names[a], self.names[b]) for a, b in zip(i, j, strict=True)]

    def to_dict(self) -> dict[str, Any]:
        return {
            "framework": "SEC" if self.sec else "ESEC",
            "cut": self.cut,
            "clusters": [list(c) for c in self.clusters()],
            "labels": dict(zip(self.names, self.labels, strict=True)),
            "zero_distance_pairs": [list(p) for p in self.zero_distance_pairs()],
        }

    def to_text(self) -> str:
        kind = "SEC" if self.sec else "ESEC"
        clusters = self.clusters()
        lines = [f"{kind}: {len(clusters)} clusters of {len(self.names)} actions "
                 f"(complete linkage, cut at distance {self.cut:g})"]
        for k, members in enumerate(clusters, start=1):
            lines.append(f"  {k:>2}: {', '.join(members)}")
        pairs = self.zero_distance_pairs()
        if pairs:
            lines.append("  zero distance: " + "; ".join(f"{a} = {b}" for a, b in pairs))
        return "\n".join(lines)


def _relabel(raw: Sequence[int]) -> tuple[int, ...]:
    """Renumber cluster ids from 1 in order of first appearance (stable across scipy)."""
    seen: dict[int, int] = {}
    return tuple(seen.setdefault(int(r), len(seen) + 1) for r in raw)


def clustering_from_similarity(similarity: Floats, names: Sequence[str], sec: bool = False,
                               params: Params | None = None) -> Clustering:
    """Complete-linkage clustering of a similarity matrix in percent (thesis §4.8)."""
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import squareform

    p = params if params is not None else default_params()
    sim = np.asarray(similarity, dtype=np.float64)
    n = len(names)
    if sim.shape != (n, n):
        raise ChainError(f"clustering: similarity matrix of shape {sim.shape} for {n} names")
    if n == 0:
        raise ChainError("clustering: no chains given")
    if n == 1:
        return Clustering(tuple(names), sim, np.zeros((0, 4)), (1,), p.cluster_cut_distance, sec)
    dist = np.clip(1.0 - sim / 100.0, 0.0, 1.0)
    dist = (dist + dist.T) / 2
    np.fill_diagonal(dist, 0.0)
    z = linkage(squareform(dist, checks=False), method="complete")
    # "distance below 0.5" (§4.8): fcluster keeps merges at <= t, so cut just below.
    t = float(np.nextafter(p.cluster_cut_distance, -np.inf))
    raw = fcluster(z, t=t, criterion="distance")
    return Clustering(tuple(names), sim, np.asarray(z, dtype=np.float64), _relabel(raw),
                      p.cluster_cut_distance, sec)


def clustering_from_chains(chains: Sequence[Chain], sec: bool = False,
                           params: Params | None = None) -> Clustering:
    """Hierarchical clustering of ``chains`` by ESEC (or SEC) similarity (thesis §4.8)."""
    if not chains:
        raise ChainError("clustering: no chains given")
    # The thesis' clustering (§4.8, its figures) compares by position, eq. 3-5.
    sim = similarity_matrix(chains, sec=sec, alignment="position")
    return clustering_from_similarity(sim, [c.name for c in chains], sec, params)


@dataclass(frozen=True)
class OnlineClustering:
    """Result of the online procedure of thesis ch. 2 Fig. 7.

    ``labels[i]`` is the cluster (from 1) of input chain ``i``; ``order`` the order in
    which chains were presented; ``best[i]`` the best similarity found for chain ``i``
    when it arrived (``nan`` for the first).
    """

    labels: tuple[int, ...]
    order: tuple[int, ...]
    best: tuple[float, ...]
    threshold: float

    @property
    def n_clusters(self) -> int:
        return max(self.labels, default=0)


def online_clustering_from_chains(chains: Sequence[Chain], params: Params | None = None,
                                  order: Sequence[int] | None = None,
                                  sec: bool = False) -> OnlineClustering:
    """Cluster chains as they arrive (thesis ch. 2 §III-E, Fig. 7).

    Each new chain is compared with every chain already clustered; if the best
    similarity is above ε it joins that member's cluster, else a new cluster opens. The
    thesis draws the order at random; pass ``order`` (a permutation) to reproduce one.
    """
    p = params if params is not None else default_params()
    n = len(chains)
    if n == 0:
        raise ChainError("online clustering: no chains given")
    seq = list(range(n)) if order is None else [int(i) for i in order]
    if sorted(seq) != list(range(n)):
        raise ChainError(f"online clustering: order is not a permutation of 0..{n - 1}")
    stack = stack_from_chains(chains, sec=sec)
    sims = np.empty((n, n))
    for i in range(n):
        sims[i] = similarity_to_many(chains[i], stack)
    labels = [0] * n
    best = [float("nan")] * n
    done: list[int] = []
    n_clusters = 0
    for i in seq:
        if done:
            s = sims[i, done]
            k = int(np.argmax(s))
            best[i] = float(s[k])
            if best[i] > p.online_cluster_threshold:
                labels[i] = labels[done[k]]
                done.append(i)
                continue
        n_clusters += 1
        labels[i] = n_clusters
        done.append(i)
    return OnlineClustering(tuple(labels), tuple(seq), tuple(best), p.online_cluster_threshold)


def majority_labels(clusters: Sequence[int], truth: Sequence[str]) -> tuple[dict[int, str], float]:
    """Name each cluster by the majority of its true labels (ties: alphabetical first) and
    the resulting classification error (thesis ch. 2 §III-E, after Fig. 7)."""
    if len(clusters) != len(truth):
        raise ChainError(f"majority labels: {len(clusters)} clusters for {len(truth)} labels")
    if not clusters:
        return {}, 0.0
    by_cluster: dict[int, Counter[str]] = {}
    for c, t in zip(clusters, truth, strict=True):
        by_cluster.setdefault(c, Counter())[t] += 1
    names = {c: min(cnt, key=lambda lab: (-cnt[lab], lab)) for c, cnt in by_cluster.items()}
    wrong = sum(names[c] != t for c, t in zip(clusters, truth, strict=True))
    return names, wrong / len(truth)


def plot_dendrograms(clusterings: Sequence[Clustering], path: str | os.PathLike[str]) -> None:
    """Write a figure with one dendrogram per clustering side by side (like thesis Fig. 6):
    distance 1 − Sim/100 on the horizontal axis, clusters below the cut coloured."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.cluster.hierarchy import dendrogram

    if not clusterings:
        raise ChainError("dendrogram: nothing to plot")
    n = max(len(c.names) for c in clusterings)
    fig, axes = plt.subplots(1, len(clusterings), figsize=(6 * len(clusterings), 1 + 0.25 * n),
                             squeeze=False)
    try:
        for ax, cl in zip(axes[0], clusterings, strict=True):
            if len(cl.names) > 1:
                dendrogram(cl.linkage, labels=list(cl.names), orientation="left", ax=ax,
                           color_threshold=cl.cut, above_threshold_color="grey")
            ax.axvline(cl.cut, color="black", linestyle="--", linewidth=0.8)
            ax.set_xlabel("distance 1 − Sim/100")
            ax.set_title(f"{'SEC' if cl.sec else 'ESEC'} ({len(cl.clusters())} clusters)")
        fig.tight_layout()
        save_figure(fig, path, tight=False)  # format from the extension: png, pdf, svg
    finally:
        plt.close(fig)
