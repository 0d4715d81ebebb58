"""``esec cluster``: hierarchical clustering of the library (thesis §4.8, Fig. 6)."""

from __future__ import annotations

import click

from esec.cli._common import (
    LibrarySource,
    emit_json,
    fail_unless_applies,
    json_option,
    library_folder_option,
    output_file,
    plot_path,
    warn,
)
from esec.learn.cluster import (
    clustering_from_chains,
    online_clustering_from_chains,
    plot_dendrograms,
)
from esec.params import Params

__all__ = ["register"]


def _online(library: LibrarySource, params: Params, sec: bool, as_json: bool) -> int:
    chains = library.chains()
    result = online_clustering_from_chains(chains, params=params, sec=sec)
    groups: dict[int, list[str]] = {}
    for chain, label in zip(chains, result.labels, strict=True):
        groups.setdefault(label, []).append(chain.name)
    clusters = [groups[k] for k in sorted(groups)]
    if as_json:
        emit_json({"framework": "SEC" if sec else "ESEC",
                   "threshold": result.threshold, "clusters": clusters}, indent=1, fractions=True)
        return 0
    print(f"{'SEC' if sec else 'ESEC'}: {len(clusters)} online clusters of {len(chains)} "
          f"actions (library order, join when similarity > {result.threshold:g} %)")
    for k, members in enumerate(clusters, start=1):
        print(f"  {k:>2}: {', '.join(members)}")
    return 0


@click.command("cluster",
               short_help="cluster the library actions by chain similarity (complete linkage)")
@click.option("--sec", is_flag=True,
              help="use the SECs (touch rows, own columns) instead of the ESECs")
@click.option("--plot", metavar="FILE", default=None,
              help="write the dendrogram; the format follows the extension (.png, .pdf, .svg); "
              "its folder must exist")
@click.option("--cut", type=float, default=None, metavar="DISTANCE",
              help="cut the tree at this distance (default 0.5, thesis §4.8)")
@click.option("--online", is_flag=True,
              help="online threshold clustering (thesis ch. 2 Fig. 7) instead")
@click.option("--threshold", type=float, default=None, metavar="PERCENT",
              help="similarity a chain must exceed to join a cluster with --online "
              "(default 57, thesis ch. 2 §IV-C)")
@json_option("print the clusters as JSON")
@library_folder_option
def cluster(sec: bool, plot: str | None, cut: float | None, online: bool,
            threshold: float | None, as_json: bool, library: LibrarySource) -> int:
    """Complete-linkage clustering of the library on the distance 1 - Sim/100 (thesis
    §4.7-4.8), cut at 0.5 unless --cut is given; or, with --online, the threshold
    clustering of thesis ch. 2 Fig. 7 in library order."""
    fail_unless_applies(threshold is not None, "--threshold", online, "with --online")
    fail_unless_applies(cut is not None, "--cut", not online, "without --online")
    fail_unless_applies(plot is not None, "--plot", not online, "without --online")
    if plot:
        output_file(plot_path(plot, "--plot"), "--plot")
    params = Params() if cut is None else Params().with_(cluster_cut_distance=cut)
    if threshold is not None:
        if 0 < threshold < 1:
            # JSON shares are fractions, this option is percent: 0.5 is most likely a slip.
            warn(f"--threshold {threshold:g} is read as {threshold:g} % similarity; "
                 f"for {100 * threshold:g} % write --threshold {100 * threshold:g}")
        params = params.with_(online_cluster_threshold=threshold)
    if online:
        return _online(library, params, sec, as_json)
    chains = library.chains()
    result = clustering_from_chains(chains, sec=sec, params=params)
    if plot:
        # Like thesis Fig. 6: the ESEC and the SEC trees side by side, this one first.
        other = clustering_from_chains(chains, sec=not sec, params=params)
        plot_dendrograms([result, other], plot_path(plot, "--plot"))
    if as_json:
        emit_json(result.to_dict(), indent=1)
    else:
        print(result.to_text())
        if plot:
            print(f"dendrogram written to {plot}")
    return 0


def register(group: click.Group) -> None:
    group.add_command(cluster)
