"""``esec validate RECORDING...``: check recordings against the format and for
plausibility, one line per file."""

from __future__ import annotations

import sys

import click

from esec.cli._common import report_findings, strict_option
from esec.errors import EsecError
from esec.recording import Recording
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
@click.argument("recordings", nargs=-1, required=True, metavar="RECORDING...")
@strict_option
def validate(recordings: tuple[str, ...], strict: bool) -> int:
    """Read each recording (.json or .json.gz) and print
    'FILE: ok (...)', or one error line naming the file and the JSON path; exit status 2
    if any is bad. Plausibility warnings (millimetres labelled metres, a wrong up axis,
    frame times that disagree with fps, near-miss field names) are printed on stderr, one
    line each; with --strict they are errors."""
    status = 0
    for path in recordings:
        try:
            rec, findings = read_recording_checked(path)
            report_findings(findings, strict)
        except EsecError as exc:
            print(f"esec: error: {exc}", file=sys.stderr, flush=True)
            status = 2
            continue
        print(summary_from_recording(rec, len(findings)), flush=True)
    return status


def register(group: click.Group) -> None:
    group.add_command(validate)
