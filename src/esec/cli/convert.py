"""``esec convert SRC --from kit-bimanual|maniac --out DIR [--episodes]``: real tracker
output to the shared recording format, and the reader options the other commands share.

Without ``--episodes`` every take becomes one recording (the inferred Ground declared, the
Hand declared where ``--hand`` names it). With ``--episodes --ground-truth FILE|DIR`` every
ground-truth episode of every hand becomes one labelled recording in ``DIR/<class>/``, ready
for ``--train DIR``.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

from esec.errors import DatasetError, ParameterError, RecordingError
from esec.params import Params
from esec.readers import FORMATS
from esec.readers.take import Take
from esec.recording import Recording, write_recording

__all__ = [
    "add_source_options",
    "ground_truth_path",
    "recording_from_args",
    "register",
    "take_folders",
    "take_from_args",
]


def add_source_options(p: argparse.ArgumentParser, hand: bool = True) -> None:
    """The options of the real-data readers (``--from`` and how to read it)."""
    g = p.add_argument_group("real tracker output")
    g.add_argument("--from", dest="source_format", choices=FORMATS, default=None,
                   help="read a take folder of this layout instead of a recording file")
    g.add_argument("--fps", type=float, default=30.0, help="frame rate of the take (30)")
    g.add_argument("--units", default="auto", choices=("auto", "m", "mm"),
                   help="units of the take's coordinates (auto: millimetres by magnitude)")
    g.add_argument("--up", default="-y", metavar="AXIS",
                   help="up axis of the take (-y: camera frame, the default; or auto)")
    g.add_argument("--classes", metavar="FILE",
                   help="JSON list of class names by class index (KIT variants differ)")
    if hand:
        g.add_argument("--hand", metavar="SIDE|ID",
                       help="the hand of a take: right, left or an object id")
    g.add_argument("--exclude-other-hand", action="store_true",
                   help="leave the other hand out instead of treating it as an object")


def _classes(args: argparse.Namespace) -> tuple[str, ...] | None:
    if not getattr(args, "classes", None):
        return None
    path = Path(args.classes)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError(f"--classes {path}: cannot read: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ParameterError(
            f"--classes {path}: line {exc.lineno}, column {exc.colno}: invalid JSON: {exc.msg}"
        ) from None
    if not isinstance(doc, list) or not all(isinstance(c, str) and c for c in doc):
        raise ParameterError(f"--classes {path}: expected a JSON list of class names")
    return tuple(doc)


def take_from_args(path: str | Path, args: argparse.Namespace, params: Params | None = None
                   ) -> Take:
    """Read the take at ``path`` with the reader named by ``args.source_format``."""
    fmt = args.source_format
    classes = _classes(args)
    if fmt == "kit-bimanual":
        from esec.readers.kit import KIT_CLASSES, read_kit_take

        return read_kit_take(path, fps=args.fps, units=args.units, up=args.up,
                             classes=classes or KIT_CLASSES, params=params)
    if fmt == "maniac":
        from esec.readers.maniac import read_maniac_take

        return read_maniac_take(path, fps=args.fps, units=args.units, up=args.up,
                                params=params)
    raise ParameterError(f"--from: expected one of {', '.join(FORMATS)}, got {fmt!r}")


def _hand_id(take: Take, hand: str | None, params: Params | None) -> str:
    from esec.episodes import hands_of_take

    hands = hands_of_take(take, params)
    if hand is None:
        return hands.get("right", next(iter(hands.values())))
    if hand in hands:
        return hands[hand]
    if hand in take.recording.ids:
        return hand
    raise ParameterError(
        f"--hand {hand!r}: expected {', '.join(hands)} or an object id of {take.source}"
    )


def recording_from_args(
    path: str | Path, args: argparse.Namespace, params: Params | None = None
) -> tuple[Take, Recording]:
    """The take at ``path`` as one recording whose Hand is ``--hand`` (default the right
    hand); the other hand is an ordinary object unless ``--exclude-other-hand``."""
    from esec.episodes import episode_recording

    take = take_from_args(path, args, params)
    hid = _hand_id(take, getattr(args, "hand", None), params)
    drop = [h for h in take.hands.values() if h != hid] if args.exclude_other_hand else []
    rec = take.recording
    sub = episode_recording(rec, hid, 0, rec.n_frames - 1, drop=drop)
    from dataclasses import replace

    return take, replace(sub, source=rec.source)


def take_folders(src: str | Path, fmt: str) -> list[Path]:
    """The take folders under ``src``: ``src`` itself when it is a take, else every folder
    below it that is one (KIT: has ``3d_objects/``; MANIAC: has ``*_pc.pcd`` files)."""
    root = Path(src)
    if fmt == "kit-bimanual":
        from esec.readers.kit import kit_take_folders

        return kit_take_folders(root)
    if not root.is_dir():
        what = "no such folder" if not root.exists() else "not a folder"
        raise DatasetError(f"{root}: {what}; expected a take folder or a folder of takes")

    def is_take(p: Path) -> bool:
        if fmt == "kit-bimanual":
            return (p / "3d_objects").is_dir() or any(p.glob("frame_*.json"))
        return any(p.glob("*_pc.pcd"))

    if is_take(root):
        return [root]
    found = sorted(p for p in root.rglob("*") if p.is_dir() and p.name != "3d_objects"
                   and is_take(p))
    if not found:
        raise DatasetError(f"{root}: no {fmt} take folders in it")
    return found


def ground_truth_path(gt: str | Path, take: Path, root: Path) -> Path:
    """The ground-truth file of ``take``: ``gt`` itself when it is a file, else
    ``gt/<the take's path>.json`` for the longest tail of the take's path that exists (the
    data set mirrors ``subject_1/task_1_k_cooking/take_0`` in both trees), so that ``gt``
    may be the ground-truth root or any folder below it."""
    from esec.readers.kit import kit_ground_truth_file

    del root  # the take's own path (as given and resolved) is matched against gt
    return kit_ground_truth_file(gt, take)


def run(args: argparse.Namespace) -> int:
    from esec.episodes import truth_recordings
    from esec.readers.kit import read_kit_ground_truth

    if args.source_format is None:
        raise ParameterError("--from: expected kit-bimanual or maniac")
    if args.episodes and not args.ground_truth:
        raise ParameterError("--episodes needs --ground-truth FILE|DIR (the episodes' classes)")
    if args.episodes and args.source_format != "kit-bimanual":
        raise ParameterError("--episodes: ground truth is read for --from kit-bimanual only")
    root = Path(args.src)
    takes = take_folders(root, args.source_format)
    out = Path(args.out)
    labels: Counter[str] = Counter()
    written = 0
    for folder in takes:
        # A single take is named by its last three folders (subject_1_task_1_..._take_0) so
        # that converting takes one by one into one folder does not overwrite files.
        rel = folder.relative_to(root) if folder != root else Path(*root.resolve().parts[-3:])
        stem = "_".join(rel.parts)
        if not args.episodes:
            take, rec = recording_from_args(folder, args)
            declared = args.hand is not None
            if not declared:
                from dataclasses import replace

                from esec.recording import ObjectInfo

                rec = replace(rec, objects=tuple(
                    ObjectInfo(o.id, o.role if o.role == "ground" else None, o.parent, o.color)
                    for o in rec.objects
                ))
            write_recording(rec, out / f"{stem}.json")
            written += 1
            continue
        take = take_from_args(folder, args)
        truth = read_kit_ground_truth(ground_truth_path(args.ground_truth, folder, root))
        for side, k, rec in truth_recordings(take, truth,
                                             exclude_other_hand=args.exclude_other_hand):
            if rec.label is None:
                raise RecordingError(rec.source, "label", "episode without a class")
            write_recording(rec, out / rec.label / f"{stem}_{side}_{k}.json")
            labels[rec.label] += 1
            written += 1
    summary = ", ".join(f"{c} {n}" for c, n in sorted(labels.items()))
    print(f"wrote {written} recording(s) from {len(takes)} take(s) to {out}"
          + (f" ({summary})" if summary else ""))
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "convert", help="convert real tracker output (KIT bimanual, MANIAC) to recordings",
        description="Read a take folder (or a folder of takes) of a real data set and write "
        "esec.recording/1 files: one per take, or with --episodes one labelled recording "
        "per ground-truth episode in OUT/<class>/ (for --train OUT).",
    )
    p.add_argument("src", metavar="SRC", help="a take folder or a folder of takes")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--episodes", action="store_true",
                   help="one labelled recording per ground-truth episode")
    p.add_argument("--ground-truth", metavar="FILE|DIR",
                   help="ground-truth file of the take, or the data set's ground-truth folder")
    add_source_options(p)
    p.set_defaults(func=run)
