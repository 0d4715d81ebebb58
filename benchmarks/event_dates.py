"""How many column dates ``Params.event_date="touch"`` (the default) moves against
``"first"`` (an event dated at the change that opened it), and whether eq. 7's action span
moves, on the recordings of one or more folders (``docs/spec-notes.md``, "Event date").

Usage: ``python benchmarks/event_dates.py DIR...``. Prints one line per folder. The
columns, their symbols and accepted frames must be the same under both (checked).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from esec.chain import chain_from_recording
from esec.errors import EsecError
from esec.learn.samples import hand_span_from_chain
from esec.params import DEFAULT_PROFILE, PROFILES
from esec.recording import dataset_files, read_recording


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--profile", default=DEFAULT_PROFILE, choices=sorted(PROFILES))
    args = ap.parse_args()
    touch = PROFILES[args.profile]
    first = dataclasses.replace(touch, event_date="first")
    for folder in args.folders:
        n = moved = total = spans = 0
        shifts: list[float] = []
        for path in dataset_files(folder).recordings:
            try:
                rec = read_recording(path)
            except EsecError:
                continue
            a, b = chain_from_recording(rec, touch), chain_from_recording(rec, first)
            if not (a.equals(b) and a.accepted_frames == b.accepted_frames):
                raise SystemExit(f"{path}: the columns differ between the two dates")
            d = np.array(a.frames) - np.array(b.frames)
            n, total = n + 1, total + d.size
            moved += int((d > 0).sum())
            shifts += [float(x) / rec.fps for x in d[d > 0]]
            spans += hand_span_from_chain(a, rec.n_frames) != hand_span_from_chain(
                b, rec.n_frames)
        mean = f"{np.mean(shifts):.3f}" if shifts else "0"
        top = f"{max(shifts):.3f}" if shifts else "0"
        print(f"{folder}: {n} recordings, {moved} of {total} column dates moved (mean "
              f"{mean} s, at most {top} s); action span moved in {spans}")


if __name__ == "__main__":
    main()
