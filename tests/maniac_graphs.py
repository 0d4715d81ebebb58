"""Synthetic MANIAC key-frame graphs written from the layout's description (the shared spec
``maniac-graph-format.md``), reproducing the quirks of the real files: several Hand ids,
no Hand, no Table (the support is a ``null`` segment), vanishing segments, fragments."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from itertools import combinations
from pathlib import Path

Pos = tuple[float, float, float]
#: (frame ID, {segment id: centroid}, touching pairs)
KeyFrame = tuple[int, Mapping[str, Pos], Iterable[tuple[str, str]]]


def graph_xml(classes: Mapping[str, str], keyframes: Iterable[KeyFrame]) -> str:
    """The GraphML.xml text: one Edge per pair of the key frame's Nodes."""
    lines = ["<?xml version='1.0' encoding='UTF-8'?>", "<GraphML>", "  <ReplaceObject>"]
    lines += [f'    <Object id="{i}" obj="{c}"/>' for i, c in classes.items()]
    lines.append("  </ReplaceObject>")
    for fid, nodes, touching in keyframes:
        touch = {frozenset(p) for p in touching}
        lines.append(f'  <KeyFrame ID="{fid}">')
        for i, (x, y, z) in nodes.items():
            lines.append(f'    <Node pos_X="{x}" pos_Y="{y}" pos_Z="{z}" type="Unknown" id="{i}"/>')
        for a, b in combinations(nodes, 2):
            rel = "Touching" if frozenset((a, b)) in touch else "NoConnection"
            lines.append(f'    <Edge target="{b}" relation="{rel}" source="{a}"/>')
        lines.append("  </KeyFrame>")
    lines.append("</GraphML>")
    return "\n".join(lines) + "\n"


def write_demo(folder: Path, classes: Mapping[str, str], keyframes: Iterable[KeyFrame],
               sec_dat: str | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "GraphML.xml").write_text(graph_xml(classes, list(keyframes)), encoding="utf-8")
    if sec_dat is not None:
        (folder / "SEC.dat").write_text(sec_dat, encoding="ascii")
    return folder


TABLE: Pos = (0.0, 0.3, 1.0)


def put_on_top(hands: tuple[str, str] = ("13", "16"), hand_class: str = "Hand",
               shift: float = 0.0, vanish: bool = False) -> tuple[dict[str, str], list[KeyFrame]]:
    """A hand takes a cup (4) from the table (3, null) and puts it on a bowl (5). The hand
    is segment ``hands[0]`` until the lift, then ``hands[1]`` (renumbered); segment 20 is
    the arm, resting on the table throughout. ``vanish``: the cup has no Node in the
    key frame of the lift."""
    h1, h2 = hands
    classes = {"3": "null", "4": "Cup", "5": "Bowl", h1: hand_class, h2: hand_class,
               "20": "Arm"}
    cup0, bowl = (-0.2 + shift, 0.25, 1.0), (0.2 + shift, 0.25, 1.0)
    arm = (0.5, 0.0, 0.9)
    kfs: list[KeyFrame] = [
        (100, {"3": TABLE, "4": cup0, "5": bowl, h1: (-0.2, -0.3, 0.8), "20": arm},
         [("4", "3"), ("5", "3"), ("20", "3")]),
        (130, {"3": TABLE, "4": cup0, "5": bowl, h1: (-0.2, 0.2, 1.0), "20": arm},
         [("4", "3"), ("5", "3"), (h1, "4"), ("20", "3")]),
        (160, {"3": TABLE, **({} if vanish else {"4": (-0.1, 0.05, 1.0)}), "5": bowl,
               h2: (-0.1, 0.0, 1.0), "20": arm},
         [("5", "3"), ("20", "3")] + ([] if vanish else [(h2, "4")])),
        (200, {"3": TABLE, "4": (0.2, 0.15, 1.0), "5": bowl, h2: (0.2, 0.1, 1.0), "20": arm},
         [("5", "3"), (h2, "4"), ("4", "5"), ("20", "3")]),
        (230, {"3": TABLE, "4": (0.2, 0.15, 1.0), "5": bowl, h2: (0.2, -0.2, 0.9), "20": arm},
         [("5", "3"), ("4", "5"), ("20", "3")]),
        (270, {"3": TABLE, "4": (0.2, 0.15, 1.0), "5": bowl, h2: (0.3, -0.5, 0.7), "20": arm},
         [("5", "3"), ("4", "5"), ("20", "3")]),
    ]
    return classes, kfs


def chop(fragment_class: str = "Slice") -> tuple[dict[str, str], list[KeyFrame]]:
    """A hand (13) takes a knife (6) and chops a cucumber (4) on the board (3, null): a new
    segment 9 of ``fragment_class`` appears touching the cucumber and the board."""
    classes = {"3": "null", "4": "Cucumber", "6": "Knife", "13": "Hand",
               "9": fragment_class}
    board, cuc, knife = TABLE, (0.0, 0.25, 1.0), (0.3, 0.25, 1.0)
    kfs: list[KeyFrame] = [
        (10, {"3": board, "4": cuc, "6": knife, "13": (0.3, -0.3, 0.8)},
         [("4", "3"), ("6", "3")]),
        (40, {"3": board, "4": cuc, "6": knife, "13": (0.3, 0.2, 1.0)},
         [("4", "3"), ("6", "3"), ("13", "6")]),
        (70, {"3": board, "4": cuc, "6": (0.1, 0.0, 1.0), "13": (0.1, -0.05, 1.0)},
         [("4", "3"), ("13", "6")]),
        (100, {"3": board, "4": cuc, "6": (0.0, 0.2, 1.0), "13": (0.0, 0.15, 1.0)},
         [("4", "3"), ("13", "6"), ("6", "4")]),
        (120, {"3": board, "4": (-0.03, 0.25, 1.0), "9": (0.05, 0.25, 1.0),
               "6": (0.02, 0.22, 1.0), "13": (0.02, 0.17, 1.0)},
         [("4", "3"), ("9", "3"), ("13", "6"), ("6", "3"), ("9", "4"), ("6", "9")]),
        (150, {"3": board, "4": (-0.03, 0.25, 1.0), "9": (0.05, 0.25, 1.0),
               "6": (0.2, 0.0, 1.0), "13": (0.2, -0.05, 1.0)},
         [("4", "3"), ("9", "3"), ("13", "6"), ("9", "4")]),
        (190, {"3": board, "4": (-0.03, 0.25, 1.0), "9": (0.05, 0.25, 1.0),
               "6": knife, "13": (0.4, -0.4, 0.8)},
         [("4", "3"), ("9", "3"), ("6", "3"), ("9", "4")]),
    ]
    return classes, kfs
