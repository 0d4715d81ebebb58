"""How many recordings of each folder get each plausibility warning (``esec validate``'s
checks, ``esec.recording.plausibility``): a check for false warnings on data that has
none to give. Usage: ``python benchmarks/plausibility_scan.py DIR...``; one line per
folder, the warnings counted by the place they name (``units``, ``up``, ``objects[i]``...).
"""

from __future__ import annotations

import argparse
import re
from collections import Counter

from esec.errors import EsecError
from esec.recording import dataset_files
from esec.recording.plausibility import read_recording_checked


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("folders", nargs="+")
    args = ap.parse_args()
    for folder in args.folders:
        n, kinds = 0, Counter[str]()
        for path in dataset_files(folder).recordings:
            try:
                _, found = read_recording_checked(path)
            except EsecError:
                continue
            n += 1
            # One count per kind and recording; object indices folded into objects[].
            kinds.update({re.sub(r"\[\d+\]", "[]", w.path) for w in found})
        shown = ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())) or "none"
        print(f"{folder}: {n} recordings; warned: {shown}")


if __name__ == "__main__":
    main()
