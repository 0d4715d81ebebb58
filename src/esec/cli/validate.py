"""``esec validate RECORDING...``: check recordings against the format and for
plausibility, one line per file."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import click

from esec.cli._common import Tuning, report_findings, strict_option, tuning_options, warn
from esec.errors import DatasetError, EsecError
from esec.recording import Recording, dataset_files
from esec.recording.plausibility import read_recording_checked

__all__ = ["register", "summary_from_recording"]


def summary_from_recording(rec: Recording, n_warnings: int = 0) -> str:
    """``FILE: ok (F frames, N objects, fps)``, the line printed for a valid file."""
    frames = "frame" if rec.n_frames == 1 else "frames"
    objects = "object" if rec.n_objects == 1 else "objects"
    warned = "" if not n_warnings else (
        f", {n_warnings} warning{'s' if n_warnings > 1 else ''}")
    return (f"{rec.source}: ok ({rec.n_frames} {frames}, {rec.n_objects} {objects}, "
            f"{rec.fps:g} fps{warned})")


@click.command("validate",
               short_help="check recordings against the esec.recording/1 format")
@click.argument("recordings", nargs=-1, required=True, metavar="RECORDING|DIR...")
@strict_option
@tuning_options(min_hold=False)
def validate(recordings: tuple[str, ...], strict: bool, tuning: Tuning) -> int:
    """Read each recording (.json or .json.gz), or every recording of a data set folder,
    and print 'FILE: ok (...)', or one error line naming the file and the JSON path; exit
    status 2 if any is bad. Plausibility warnings (millimetres or centimetres labelled
    metres, a wrong up axis, frame times that disagree with fps, near-miss field names, a
    declared hand in no frame, a hand that touches no object or only still ones while
    another moves along with it) are printed on stderr, one line each; with --strict they
    are errors. The hand's touches are judged at the profile's contact_tolerance (--param
    contact_tolerance=... as for the other commands). In a folder, JSON files that are
    plainly not recordings (notes, another program's output) are named in one warning and
    skipped (with --strict: an error)."""
    tolerance = tuning.params().contact_tolerance
    status = 0
    for path in _expanded(recordings, strict):
        if isinstance(path, EsecError):
            print(f"esec: error: {path}", file=sys.stderr, flush=True)
            status = 2
            continue
        try:
            rec, findings = read_recording_checked(path, tolerance)
            report_findings(findings, strict)
        except EsecError as exc:
            print(f"esec: error: {exc}", file=sys.stderr, flush=True)
            status = 2
            continue
        print(summary_from_recording(rec, len(findings)), flush=True)
    return status


def _expanded(paths: tuple[str, ...], strict: bool) -> Iterator[str | EsecError]:
    """Each argument, a folder replaced by its recordings (a folder that cannot be read,
    or skipped files under --strict, as the error to print)."""
    for path in paths:
        if not Path(path).is_dir():
            yield path
            continue
        try:
            files = dataset_files(path)
        except EsecError as exc:
            yield exc
            continue
        if files.skipped:
            note = files.skipped_note(path)
            if strict:
                yield DatasetError(note + "; --strict refuses them")
            else:
                warn(note)
        yield from (str(p) for p in files.recordings)


def register(group: click.Group) -> None:
    group.add_command(validate)
