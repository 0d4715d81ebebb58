"""``esec validate RECORDING...``: check recordings against the format, one line per file."""

from __future__ import annotations

import sys

import click

from esec.errors import EsecError
from esec.recording import Recording, read_recording

__all__ = ["register", "summary_from_recording"]


def summary_from_recording(rec: Recording) -> str:
    """``FILE: ok (F frames, N objects, fps)``, the line printed for a valid file."""
    frames = "frame" if rec.n_frames == 1 else "frames"
    objects = "object" if rec.n_objects == 1 else "objects"
    return f"{rec.source}: ok ({rec.n_frames} {frames}, {rec.n_objects} {objects}, {rec.fps:g} fps)"


@click.command("validate", short_help="check recordings against the esec.recording/1 format")
@click.argument("recordings", nargs=-1, required=True, metavar="RECORDING...")
def validate(recordings: tuple[str, ...]) -> int:
    """Read each recording (.json or .json.gz) and print 'FILE: ok (...)', or one error
    line naming the file and the JSON path; exit status 2 if any is bad."""
    status = 0
    for path in recordings:
        try:
            rec = read_recording(path)
        except EsecError as exc:
            print(f"esec: error: {exc}", file=sys.stderr, flush=True)
            status = 2
            continue
        print(summary_from_recording(rec), flush=True)
    return status


def register(group: click.Group) -> None:
    group.add_command(validate)
