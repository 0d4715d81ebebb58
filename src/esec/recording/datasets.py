"""Data sets: a folder of recordings, one sub-folder per action class (format spec,
"Files")."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path

from esec.errors import DatasetError
from esec.fileio import progress
from esec.recording.model import Recording
from esec.recording.objects import (
    _LABEL,
)
from esec.recording.parse import (
    read_recording,
)


def _is_recording_file(p: Path) -> bool:
    return p.is_file() and not p.name.startswith(".") and p.name.endswith((".json", ".json.gz"))


def dataset_paths(folder: str | Path) -> list[Path]:
    """The recording files of a data set folder, sorted: ``*.json`` and ``*.json.gz`` in
    the folder itself and in its sub-folders (one per action class)."""
    root = Path(folder)
    if not root.is_dir():
        what = "no such folder" if not root.exists() else "not a folder"
        raise DatasetError(f"{root}: {what}; expected a data set folder of recordings")
    found: list[Path] = []
    for entry in sorted(root.iterdir()):
        if entry.is_dir() and not entry.name.startswith("."):
            found.extend(p for p in sorted(entry.iterdir()) if _is_recording_file(p))
        elif _is_recording_file(entry):
            found.append(entry)
    if not found:
        raise DatasetError(f"{root}: no recordings (*.json, *.json.gz) in it or its sub-folders")
    return sorted(found)


def _labelled(paths: Sequence[Path], root: Path) -> Iterator[Recording]:
    for p in paths:
        yield labelled_recording(p, root)


def labelled_recording(path: str | Path, root: str | Path) -> Recording:
    """Read one recording of the data set ``root`` with its label: its ``label`` field, or
    the name of its sub-folder (format spec, "Files")."""
    p, root = Path(path), Path(root)
    rec = read_recording(p)
    if rec.label is not None:
        return rec
    if p.parent != root:
        # format spec "Files": the folder names the class where the file does not.
        if not _LABEL.match(p.parent.name):
            raise DatasetError(
                f"{p}: no label, and the folder name {p.parent.name!r} is not a lower-case "
                'identifier such as "put_on_top"; rename the folder or set "label"'
            )
        return replace(rec, label=p.parent.name)
    raise DatasetError(
        f"{p}: no label; a recording directly in the data set folder needs a "
        '"label" field (or move it into a sub-folder named after its class)'
    )


def read_dataset(folder: str | Path) -> list[Recording]:
    """Every recording of a data set folder, each with its label (the ``label`` field wins
    over the sub-folder name). Shows progress on a terminal."""
    root = Path(folder)
    paths = dataset_paths(root)
    return list(progress(_labelled(paths, root), len(paths), f"reading {root}"))
