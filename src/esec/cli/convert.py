"""``esec convert SRC --from kit-bimanual|maniac --out DIR [--episodes]``: real tracker
output to the shared recording format.

Without ``--episodes`` every take becomes one recording (the inferred Ground declared, the
Hand declared where ``--hand`` names it). With ``--episodes --ground-truth FILE|DIR`` every
ground-truth episode of every hand becomes one labelled recording in ``DIR/<class>/``, ready
for ``--train DIR``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

import click

from esec.cli._common import (
    Source,
    ground_truth_path,
    source_options,
    take_folders,
    terminal_progress,
)
from esec.errors import ParameterError, RecordingError
from esec.recording import write_recording

__all__ = ["register"]


@click.command("convert",
               short_help="convert real tracker output (KIT bimanual, MANIAC) to recordings")
@click.argument("src", metavar="SRC")
@click.option("--out", required=True, metavar="DIR", help="output folder")
@click.option("--episodes", is_flag=True,
              help="one labelled recording per ground-truth episode")
@click.option("--ground-truth", metavar="FILE|DIR",
              help="ground-truth file of the take, or the data set's ground-truth folder")
@source_options()
def convert(src: str, out: str, episodes: bool, ground_truth: str | None,
            source: Source) -> int:
    """Read a take folder (or a folder of takes) of a real data set and write
    esec.recording/1 files: one per take, or with --episodes one labelled recording per
    ground-truth episode in OUT/<class>/ (for --train OUT)."""
    from esec.episodes import truth_recordings
    from esec.readers.kit import read_kit_ground_truth
    from esec.recording import ObjectInfo

    if source.fmt is None:
        raise ParameterError("--from: expected kit-bimanual, maniac or maniac-graph")
    if source.fmt == "maniac-graph":
        if episodes or ground_truth:
            raise ParameterError("--episodes: ground truth is read for --from kit-bimanual only")
        return _convert_graphs(src, out, source)
    if episodes and not ground_truth:
        raise ParameterError("--episodes needs --ground-truth FILE|DIR (the episodes' classes)")
    if episodes and source.fmt != "kit-bimanual":
        raise ParameterError("--episodes: ground truth is read for --from kit-bimanual only")
    if ground_truth and not episodes:
        raise ParameterError("--ground-truth applies only with --episodes")
    root = Path(src)
    takes = take_folders(root, source.fmt)
    dest = Path(out)
    labels: Counter[str] = Counter()
    written = 0
    with terminal_progress():
        for folder in takes:
            # A single take is named by its last three folders (subject_1_task_1_..._take_0)
            # so that converting takes one by one into one folder does not overwrite files.
            rel = (folder.relative_to(root) if folder != root
                   else Path(*root.resolve().parts[-3:]))
            stem = "_".join(rel.parts)
            if not episodes:
                _, rec = source.recording(folder)
                if source.hand is None:
                    rec = replace(rec, objects=tuple(
                        ObjectInfo(o.id, o.role if o.role == "ground" else None, o.parent,
                                   o.color)
                        for o in rec.objects
                    ))
                write_recording(rec, dest / f"{stem}.json")
                written += 1
                continue
            take = source.take(folder)
            truth = read_kit_ground_truth(ground_truth_path(ground_truth or "", folder, root))
            for side, k, rec in truth_recordings(
                    take, truth, exclude_other_hand=source.exclude_other_hand):
                if rec.label is None:
                    raise RecordingError(rec.source, "label", "episode without a class")
                write_recording(rec, dest / rec.label / f"{stem}_{side}_{k}.json")
                labels[rec.label] += 1
                written += 1
    summary = ", ".join(f"{c} {n}" for c, n in sorted(labels.items()))
    print(f"wrote {written} recording(s) from {len(takes)} take(s) to {dest}"
          + (f" ({summary})" if summary else ""))
    return 0


def _convert_graphs(src: str, out: str, source: Source) -> int:
    """MANIAC key-frame graphs have centroids and contacts but no boxes, so they do not
    make recordings: each demonstration becomes its chain (esec.chain/1, kind sec+dsr,
    with how the roles were decided and the reader's notes) in OUT/<label>/<demo>.chain.json.
    """
    import json

    from esec.fileio import atomic_write_text
    from esec.keyframes import extraction_from_graph
    from esec.readers.maniac_graph import demonstration_folders, read_keyframe_graph

    folders = demonstration_folders(src)
    dest = Path(out)
    docs = []
    with terminal_progress():
        for folder in folders:  # everything is read before anything is written
            ge = extraction_from_graph(read_keyframe_graph(folder))
            doc = ge.chain.to_dict()
            doc["how"] = {k: ge.roles.how.get(k) for k in ("hand", "ground", "1", "2", "3")}
            doc["notes"] = list(ge.notes)
            rel = folder.relative_to(src) if folder != Path(src) else Path(folder.name)
            stem = "_".join(p for p in rel.parts if not p.endswith("_SECs"))
            docs.append((dest / (ge.chain.name or "unlabelled") / f"{stem}.chain.json", doc))
    labels: Counter[str] = Counter()
    for path, doc in docs:
        atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
        labels[path.parent.name] += 1
    summary = ", ".join(f"{c} {n}" for c, n in sorted(labels.items()))
    print(f"wrote {len(docs)} chain(s) of {len(folders)} demonstration(s) to {dest} ({summary})")
    return 0


def register(group: click.Group) -> None:
    group.add_command(convert)
