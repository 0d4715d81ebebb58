"""``esec convert SRC --from kit-bimanual|maniac --out DIR [--episodes]``: real tracker
output to the shared recording format.

Without ``--episodes`` every take becomes one recording with the inferred Ground and the
Hand declared: ``--hand``, by default the take's right hand, as in every command that reads
a take (``extract --from``), so that extracting the file gives the same chain. With
``--episodes --ground-truth FILE|DIR`` every ground-truth episode of every hand becomes one
labelled recording in ``DIR/<class>/``, ready for ``--train DIR``.

Names come from the take's identity (:func:`take_stem`): in the KIT layout its path from the
subject folder on (``subject_2_task_1_k_cooking_take_0.json``, episodes
``<class>/subject_2_task_1_k_cooking_take_0_left_0.json``), so that the takes of several
subjects, converted at once or one by one, never share a name. Every take is read and
converted before anything is written, and the files land all or none; a file of the same
name already in ``--out`` is an error (``--force`` replaces it).
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path
from typing import Any

import click

from esec.cli._common import (
    Source,
    force_option,
    graph_hand,
    ground_truth_path,
    output_folder,
    refuse_existing,
    refuse_for_graphs,
    report_repairs,
    source_options,
    take_folders,
    terminal_progress,
    warn,
    warn_graph,
)
from esec.errors import EsecError, ParameterError, RecordingError
from esec.fileio import all_or_nothing
from esec.recording import write_recording

__all__ = ["register", "take_stem"]


def take_stem(folder: Path, root: Path) -> str:
    """The name of the take ``folder`` (found under ``root``) in converted files: from the
    last ``subject_*`` folder of its real path on (the KIT layout:
    ``subject_2_task_1_k_cooking_take_0``), else its path below ``root`` (a single take:
    its own folder's name), joined by ``_``. Where the take is read from (the working
    folder, a link) does not enter the name."""
    parts = folder.resolve().parts
    subjects = [i for i, part in enumerate(parts) if part.startswith("subject_")]
    if subjects:
        return "_".join(parts[subjects[-1]:])
    rel = folder.relative_to(root).parts if folder != root else (folder.resolve().name,)
    return "_".join(rel)


@click.command("convert",
               short_help="convert real tracker output (KIT bimanual, MANIAC) to recordings")
@click.argument("src", metavar="SRC")
@click.option("--out", required=True, metavar="DIR", help="output folder")
@click.option("--episodes", is_flag=True,
              help="one labelled recording per ground-truth episode")
@click.option("--ground-truth", metavar="FILE|DIR",
              help="ground-truth file of the take, or the data set's ground-truth folder")
@force_option("files of the same name are there")
@source_options()
def convert(src: str, out: str, episodes: bool, ground_truth: str | None, force: bool,
            source: Source) -> int:
    """Read a take folder (or a folder of takes) of a real data set and write
    esec.recording/1 files: one per take, or with --episodes one labelled recording per
    ground-truth episode in OUT/<class>/ (for --train OUT). MANIAC key-frame graphs
    (--from maniac-graph) have no boxes and make no recordings: each demonstration's chain
    is written as OUT/<label>/<demo>.chain.json (esec.chain/1, kind sec+dsr, with how its
    roles were decided), a folder that --train, evaluate and classify read. Files are
    named by the take (KIT layout: subject_2_task_1_k_cooking_take_0.json; episodes
    <class>/..._take_0_left_0.json). Every take is converted before anything is written:
    one bad take writes nothing. OUT is made if missing (the folder above it must exist);
    a file of the same name in OUT is an error unless --force."""
    from esec.episodes import truth_recordings
    from esec.readers.kit import read_kit_ground_truth

    if source.fmt is None:
        raise ParameterError("--from: expected kit-bimanual, maniac or maniac-graph")
    if source.fmt == "maniac-graph":
        if episodes or ground_truth:
            raise ParameterError("--episodes: ground truth is read for --from kit-bimanual only")
        refuse_for_graphs(source)
        return _convert_graphs(src, out, source, force)
    if episodes and not ground_truth:
        raise ParameterError("--episodes needs --ground-truth FILE|DIR (the episodes' classes)")
    if episodes and source.fmt != "kit-bimanual":
        raise ParameterError("--episodes: ground truth is read for --from kit-bimanual only")
    if ground_truth and not episodes:
        raise ParameterError("--ground-truth applies only with --episodes")
    dest = output_folder(out, "--out")
    root = Path(src)
    takes = take_folders(root, source.fmt)
    stems = [take_stem(folder, root) for folder in takes]
    for k, stem in enumerate(stems):  # only a pathological layout repeats a name
        if stem in stems[:k]:
            raise ParameterError(f"{src}: takes {takes[stems.index(stem)]} and {takes[k]} "
                                 f"would both be named {stem}; convert them one at a time")
    # A take converted before is refused at once, not after reading every take.
    before = [dest / f"{stem}.json" for stem in stems] if not episodes else [
        hit for stem in stems for hit in sorted(dest.glob(f"*/{stem}_*_[0-9]*.json"))]
    refuse_existing(dest, before, force)
    labels: Counter[str] = Counter()
    paths: list[Path] = []
    clouds = False
    read: list[Any] = []  # the takes, for the reader's repairs
    with terminal_progress(), all_or_nothing():  # one bad take: nothing lands
        for folder, stem in zip(takes, stems, strict=True):
            if not episodes:
                # The Hand declared is the one every take-reading command uses (--hand,
                # default the right hand): extracting the file gives extract --from's chain.
                take, rec = source.recording(folder, repairs=False)
                read.append(take)
                paths.append(dest / f"{stem}.json")
                clouds = clouds or rec.points is not None
                write_recording(rec, paths[-1], drop_points=True)  # said below
                continue
            take = source.take(folder)
            read.append(take)
            truth = read_kit_ground_truth(ground_truth_path(ground_truth or "", folder, root))
            for side, k, rec in truth_recordings(
                    take, truth, exclude_other_hand=source.exclude_other_hand):
                if rec.label is None:
                    raise RecordingError(rec.source, "label", "episode without a class")
                paths.append(dest / rec.label / f"{stem}_{side}_{k}.json")
                clouds = clouds or rec.points is not None
                write_recording(rec, paths[-1], drop_points=True)  # said below
                labels[rec.label] += 1
        refuse_existing(dest, paths, force)  # the episodes' own names, now known
    report_repairs(read)
    written = len(paths)
    summary = ", ".join(f"{c} {n}" for c, n in sorted(labels.items()))
    print(f"wrote {written} recording(s) from {len(takes)} take(s) to {dest}"
          + (f" ({summary})" if summary else ""))
    if clouds:
        print("point clouds written as their boxes (the recording format carries boxes)")
    if not episodes:
        print("hand: " + (f"--hand {source.hand}" if source.hand is not None else
                          "each take's right hand, the default (--hand left or an object "
                          "id for another)"))
    return 0


def _convert_graphs(src: str, out: str, source: Source, force: bool) -> int:
    """MANIAC key-frame graphs have centroids and contacts but no boxes, so they do not
    make recordings: each demonstration becomes its chain (esec.chain/1, kind sec+dsr,
    with how the roles were decided and the reader's notes) in OUT/<label>/<demo>.chain.json.
    """
    import json

    from esec.fileio import atomic_write_text
    from esec.keyframes import CHAIN_SUFFIX, chain_document, extraction_from_graph
    from esec.readers.maniac_graph import (
        demonstration_folders,
        incomplete_folders,
        read_keyframe_graph,
    )

    dest = output_folder(out, "--out")
    folders = demonstration_folders(src)
    skipped = incomplete_folders(src)
    if skipped:
        warn(f"{src}: skipped {len(skipped)} folder(s) without a GraphML.xml demonstration: "
             + ", ".join(str(p) for p in skipped[:10])
             + (f" and {len(skipped) - 10} more" if len(skipped) > 10 else ""))
    docs = []
    with terminal_progress():
        bad: list[EsecError] = []
        for folder in folders:  # everything is read before anything is written
            try:
                ge = extraction_from_graph(read_keyframe_graph(folder), None,
                                           graph_hand(source.hand))
            except EsecError as exc:  # every bad demonstration named, not only the first
                bad.append(exc)
                continue
            warn_graph(str(folder), ge.warnings)
            doc = chain_document(ge)
            rel = folder.relative_to(src) if folder != Path(src) else Path(folder.name)
            stem = "_".join(p for p in rel.parts if not p.endswith("_SECs"))
            docs.append((dest / (ge.chain.name or "unlabelled") / f"{stem}{CHAIN_SUFFIX}", doc))
    if bad:
        for first in bad[:-1]:
            print(f"esec: error: {first}", file=sys.stderr, flush=True)
        raise bad[-1]
    refuse_existing(dest, [path for path, _ in docs], force)
    labels: Counter[str] = Counter()
    with all_or_nothing():
        for path, doc in docs:
            atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
            labels[path.parent.name] += 1
    summary = ", ".join(f"{c} {n}" for c, n in sorted(labels.items()))
    print(f"wrote {len(docs)} chain(s) of {len(folders)} demonstration(s) to {dest} ({summary})")
    print(f"chains, not recordings (key frames carry no boxes): train and test on them with "
          f"--train {dest} or esec evaluate {dest}")
    return 0


def register(group: click.Group) -> None:
    group.add_command(convert)
