"""``esec simulate --out DIR --per-class N --seed S [--noise none|low|high] [--actions a,b]
[--points] [--fps F] [--style a|b|mixed] [--tracker vr|mocap|rgbd]``:
a data set of simulated VR cube scenes (thesis ch. 5), one folder per class.

Each recording is ``DIR/<action>/<action>_<k>.json`` with ``label`` set; with ``--points``
an ``.npz`` sidecar beside it holds the point clouds (layout: ``esec.sim.points_to_npz``).
The same seed gives the same files byte for byte.
"""

from __future__ import annotations

import click

from esec.cli._common import terminal_progress
from esec.errors import ParameterError
from esec.sim import ACTIONS, actions_from_text, simulate_dataset
from esec.sim.noise import NoiseLevel
from esec.sim.style import StyleName
from esec.sim.trackers import TrackerName

__all__ = ["register"]


@click.command("simulate", short_help="write simulated recordings of the ten VR cube actions")
@click.option("--out", required=True, metavar="DIR", help="output folder")
@click.option("--per-class", type=int, default=30, metavar="N",
              help="recordings per action (default 30, as in thesis ch. 5)")
@click.option("--seed", type=int, default=0, metavar="S", show_default=True,
              help="random seed: the same seed writes the same scenes")
@click.option("--noise", type=click.Choice([v.value for v in NoiseLevel]), default="none",
              help="noise level (default none)")
@click.option("--actions", metavar="A,B", default=None,
              help=f"comma-separated actions (default all: {','.join(ACTIONS)})")
@click.option("--points", is_flag=True,
              help="also write point clouds (.npz beside each recording)")
@click.option("--fps", type=float, default=None,
              help="frames per second (default: drawn per scene from 15, 30, 60, 90)")
@click.option("--style", type=click.Choice([v.value for v in StyleName]), default="mixed",
              help="motion style: a, b (disjoint ranges of speeds, paths, pauses, sizes) "
                   "or mixed (one of them per scene; default)")
@click.option("--tracker", type=click.Choice([v.value for v in TrackerName]), default="vr",
              help="tracker model: vr (exact; default), mocap, rgbd")
def simulate(out: str, per_class: int, seed: int, noise: str, actions: str | None,
             points: bool, fps: float | None, style: str, tracker: str) -> int:
    """Simulate the thesis' virtual-reality cube scenes (chop, cut, hide, uncover,
    put_on_top, take_down, lay, push, shake, stir): a red hand cube, a table and coloured
    cubes, with optional tracker noise and point clouds."""
    if per_class < 1:
        raise ParameterError(f"--per-class: expected a whole number >= 1, got {per_class}")
    if seed < 0:
        raise ParameterError(f"--seed: expected a whole number >= 0, got {seed}")
    chosen = actions_from_text(actions) if actions is not None else ACTIONS
    with terminal_progress():
        paths = simulate_dataset(
            out, per_class, seed, noise, chosen, points, fps=fps, style=style, tracker=tracker
        )
    print(f"wrote {len(paths)} recording{'' if len(paths) == 1 else 's'} to {out}")
    return 0


def register(group: click.Group) -> None:
    group.add_command(simulate)
