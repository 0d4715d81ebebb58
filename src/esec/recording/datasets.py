"""Data sets: a folder of recordings, one sub-folder per action class (format spec,
"Files")."""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from esec.errors import DatasetError, EsecError, SkippedFileWarning
from esec.fileio import progress
from esec.recording.model import Recording
from esec.recording.objects import (
    _LABEL,
)
from esec.recording.parse import (
    read_document,
    read_recording,
)
from esec.recording.validate import _kind


def _is_recording_file(p: Path) -> bool:
    return p.is_file() and not p.name.startswith(".") and p.name.endswith((".json", ".json.gz"))


@dataclass(frozen=True)
class DatasetFiles:
    """The files of a data set folder: its recordings, and the JSON files in it that are
    not recordings (each with the reason), which a data set skips."""

    recordings: tuple[Path, ...]
    skipped: tuple[tuple[Path, str], ...] = ()

    def skipped_note(self, folder: str | Path, limit: int = 3) -> str:
        """One line naming the skipped files (the first ``limit``) and why; "" if none."""
        if not self.skipped:
            return ""
        n = len(self.skipped)
        shown = "; ".join(f"{p.relative_to(folder) if p.is_relative_to(folder) else p} "
                          f"({why})" for p, why in self.skipped[:limit])
        more = f"; and {n - limit} more" if n > limit else ""
        files = "file that is not a recording" if n == 1 else "files that are not recordings"
        return f"{folder}: skipped {n} {files}: {shown}{more}"


def not_a_recording(path: str | Path) -> str | None:
    """Why the JSON file ``path`` is plainly no recording (format spec, "Files": a data set
    is a folder of recordings; other JSON beside them, such as notes or an evaluation's
    output, is not one), or ``None``: it claims to be one, or cannot be read, and the
    reader then reports what is wrong with it. Plainly no recording: a JSON value that is
    not an object, an object with neither ``format`` nor ``frames``, or another esec file
    format (``esec.chain/1``)."""
    try:
        doc = read_document(path)
    except EsecError:
        return None
    if not isinstance(doc, Mapping):
        return f"its top level is {_kind(doc)}, not an object"
    fmt = doc.get("format")
    if fmt is None and "frames" not in doc:
        return 'a JSON object with neither "format" nor "frames"'
    if isinstance(fmt, str) and fmt.startswith("esec.") and not fmt.startswith(
            "esec.recording/"):
        return f"an esec file of format {fmt!r}"
    return None


def dataset_files(folder: str | Path) -> DatasetFiles:
    """The recording files of a data set folder, sorted (``*.json`` and ``*.json.gz`` in
    the folder itself and in its sub-folders, one per action class), and the JSON files
    among them that are plainly not recordings (:func:`not_a_recording`)."""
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
        # A MANIAC key-frame release looks like a data set but holds no JSON: say so.
        graphs = next(root.glob("**/*_SECs/*/GraphML.xml"), None) is not None
        hint = ("; it holds MANIAC key-frame graphs (<ACTION>_SECs/*/GraphML.xml): read them "
                "with --from maniac-graph (Python: esec.keyframes.samples_from_graph_dataset)"
                if graphs else "")
        raise DatasetError(f"{root}: no recordings (*.json, *.json.gz) in it or its "
                           f"sub-folders{hint}")
    recordings: list[Path] = []
    skipped: list[tuple[Path, str]] = []
    for p in sorted(found):
        why = not_a_recording(p)
        if why is None:
            recordings.append(p)
        else:
            skipped.append((p, why))
    if not recordings:
        raise DatasetError(DatasetFiles((), tuple(skipped)).skipped_note(root)
                           + "; no recordings left")
    return DatasetFiles(tuple(recordings), tuple(skipped))


def dataset_paths(folder: str | Path) -> list[Path]:
    """The recording files of a data set folder, sorted (:func:`dataset_files`). JSON
    files that are plainly not recordings are skipped, each skip reported by a
    :class:`~esec.errors.SkippedFileWarning` (never silently)."""
    files = dataset_files(folder)
    if files.skipped:
        warnings.warn(files.skipped_note(folder), SkippedFileWarning, stacklevel=2)
    return list(files.recordings)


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
