"""``esec simulate --out DIR --per-class N --seed S [--noise none|low|high] [--actions a,b]
[--points]``: a data set of simulated VR cube scenes (thesis ch. 5), one folder per class.

Each recording is ``DIR/<action>/<action>_<k>.json`` with ``label`` set; with ``--points``
an ``.npz`` sidecar beside it holds the point clouds (layout: ``esec.sim.points_to_npz``).
The same seed gives the same files byte for byte.
"""

from __future__ import annotations

import argparse

from esec.errors import ParameterError
from esec.sim import ACTIONS, actions_from_text, simulate_dataset
from esec.sim.noise import NoiseLevel

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    if args.per_class < 1:
        raise ParameterError(f"--per-class: expected a whole number >= 1, got {args.per_class}")
    if args.seed < 0:
        raise ParameterError(f"--seed: expected a whole number >= 0, got {args.seed}")
    actions = actions_from_text(args.actions) if args.actions is not None else ACTIONS
    paths = simulate_dataset(
        args.out, args.per_class, args.seed, args.noise, actions, args.points, fps=args.fps
    )
    print(f"wrote {len(paths)} recordings to {args.out}")
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="write simulated recordings of the ten VR cube actions",
        description=(
            "Simulate the thesis' virtual-reality cube scenes (chop, cut, hide, uncover, "
            "put_on_top, take_down, lay, push, shake, stir): a red hand cube, a table and "
            "coloured cubes, with optional tracker noise and point clouds."
        ),
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument(
        "--per-class",
        type=int,
        default=30,
        metavar="N",
        help="recordings per action (default 30, as in thesis ch. 5)",
    )
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="random seed")
    parser.add_argument(
        "--noise",
        choices=[v.value for v in NoiseLevel],
        default="none",
        help="noise level (default none)",
    )
    parser.add_argument(
        "--actions",
        metavar="A,B",
        default=None,
        help=f"comma-separated actions (default all: {','.join(ACTIONS)})",
    )
    parser.add_argument(
        "--points", action="store_true", help="also write point clouds (.npz beside each recording)"
    )
    parser.add_argument(
        "--fps",
        type=float,
        default=None,
        help="frames per second (default: drawn per scene from 15, 30, 60, 90)",
    )
    parser.set_defaults(func=run)
