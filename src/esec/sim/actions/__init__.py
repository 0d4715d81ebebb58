"""The ten actions of the thesis' virtual-reality experiment (thesis ch. 5, "Action
Types") as a registry: name → a function that lays out the action's objects on a staged
:class:`~esec.sim.build.Build` and moves the hand through it with the shared primitives.

>>> from esec.sim.actions import ACTIONS
>>> ACTIONS[:3]
('chop', 'cut', 'hide')
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final

from esec.sim.actions import moves, tools, transfer
from esec.sim.build import Build

__all__ = ["ACTIONS", "REGISTRY", "ActionFn"]

ActionFn = Callable[[Build], None]

#: Every action, in the thesis' order (names as in the library).
REGISTRY: Final[dict[str, ActionFn]] = {
    "chop": tools.chop,
    "cut": tools.cut,
    "hide": transfer.hide,
    "uncover": transfer.uncover,
    "put_on_top": transfer.put_on_top,
    "take_down": transfer.take_down,
    "lay": moves.lay,
    "push": moves.push,
    "shake": moves.shake,
    "stir": tools.stir,
}

ACTIONS: Final = tuple(REGISTRY)
