"""The prediction tree of thesis §4.10 (Fig. 9) and the event-based prediction power.

All first columns are compared and actions with the same first column form one set; each
set is split by the second column, and so on, until every set has one member or an
action's columns are exhausted (thesis §4.10, "Decision Tree"). An action's *prediction
event* ``E`` is the column (counted from 1) after which it is alone in its set; its
prediction power is ``P_E = (1 − E/N)·100`` with ``N`` its number of columns (eq. 6).

An action whose columns run out while it still shares its set (its chain equals another's,
or is a prefix of a longer one) is never told apart: ``E = N``, ``P_E = 0`` and
``distinguishable`` is false (``docs/spec-notes.md``, "Prediction event").
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from esec.chain import Chain, sec_from_chain
from esec.errors import ChainError
from esec.vocabulary import counted

__all__ = [
    "ActionPrediction",
    "PredictionTree",
    "TreeNode",
    "tree_from_chains",
]


@dataclass(frozen=True)
class TreeNode:
    """A set of actions that agree on their first ``depth`` columns.

    ``ended`` are members whose chain has exactly ``depth`` columns while other members
    remain: they can never be told apart from the rest of the set.
    """

    depth: int
    members: tuple[str, ...]
    children: tuple[TreeNode, ...] = ()
    ended: tuple[str, ...] = ()

    def walk(self) -> Iterator[TreeNode]:
        """This node and all below it, depth first."""
        yield self
        for child in self.children:
            yield from child.walk()


@dataclass(frozen=True)
class ActionPrediction:
    """One action's row of the prediction table (thesis §4.10, eq. 6)."""

    name: str
    column: int  # E: columns seen when it became unique (N when never)
    columns: int  # N
    prediction_power: float  # P_E in percent
    distinguishable: bool
    twins: tuple[str, ...] = ()  # actions it shares its last set with when not distinguishable


@dataclass(frozen=True)
class PredictionTree:
    """The tree over a library, and every action's prediction event."""

    root: TreeNode
    actions: Mapping[str, ActionPrediction]
    sec: bool

    @property
    def distinguishable(self) -> int:
        return sum(a.distinguishable for a in self.actions.values())

    @property
    def mean_prediction_power(self) -> float:
        """Mean P_E over all actions; actions never told apart count with 0 %."""
        values = [a.prediction_power for a in self.actions.values()]
        return sum(values) / len(values) if values else 0.0

    @property
    def columns_needed(self) -> int:
        """The largest E over the distinguishable actions (thesis: at most 8 for ESEC)."""
        return max((a.column for a in self.actions.values() if a.distinguishable), default=0)

    def unique_per_column(self) -> dict[int, int]:
        """How many actions become unique at each column E (thesis Fig. 9 / §5.4.1)."""
        counts: dict[int, int] = {}
        for a in self.actions.values():
            if a.distinguishable:
                counts[a.column] = counts.get(a.column, 0) + 1
        return dict(sorted(counts.items()))

    def to_dict(self) -> dict[str, Any]:
        """The ``esec tree --json`` document."""
        return {
            "actions": {
                name: {
                    "column": a.column,
                    "columns": a.columns,
                    "prediction_power": a.prediction_power,
                    "distinguishable": a.distinguishable,
                }
                for name, a in self.actions.items()
            },
            "distinguishable": self.distinguishable,
            "mean_prediction_power": self.mean_prediction_power,
        }

    def to_text(self) -> str:
        """The tree as indented text, runs of columns that split nothing merged into one
        line (``[1-2]``), followed by the per-action table."""
        kind = "SEC" if self.sec else "ESEC"
        lines = [f"{kind} prediction tree over {counted(len(self.actions), 'action')}"]
        for child in self.root.children:
            _tree_lines(child, 0, self.actions, lines)
        lines.append("")
        width = max([6, *(len(n) for n in self.actions)])
        lines.append(f"{'action':<{width}}  {'E':>3}  {'N':>3}  {'P_E %':>7}  distinguishable")
        for name, a in self.actions.items():
            note = "yes" if a.distinguishable else "no (not told from " + ", ".join(a.twins) + ")"
            lines.append(
                f"{name:<{width}}  {a.column:>3}  {a.columns:>3}  "
                f"{a.prediction_power:>7.2f}  {note}"
            )
        lines.append("")
        per_col = ", ".join(f"{n} at column {c}" for c, n in self.unique_per_column().items())
        lines.append(
            f"distinguishable: {self.distinguishable}/{len(self.actions)}; "
            f"mean P_E: {self.mean_prediction_power:.2f} %; columns needed: "
            f"{self.columns_needed}; unique: {per_col or 'none'}"
        )
        return "\n".join(lines)


def _tree_lines(node: TreeNode, indent: int, actions: Mapping[str, ActionPrediction],
                lines: list[str]) -> None:
    first = node.depth
    # Merge the columns that do not split this set: one line for the run.
    while len(node.children) == 1 and not node.ended and len(node.members) > 1:
        node = node.children[0]
    span = f"[{first}]" if node.depth == first else f"[{first}-{node.depth}]"
    pad = "  " * indent
    if len(node.members) == 1:
        a = actions[node.members[0]]
        lines.append(f"{pad}{span} {a.name}  E={a.column}/{a.columns}  "
                     f"P_E={a.prediction_power:.2f}%")
        return
    lines.append(f"{pad}{span} {counted(len(node.members), 'action')}")
    if node.ended:
        lines.append(f"{pad}  (never told apart: {', '.join(node.members)})"
                     if not node.children else
                     f"{pad}  (ends here, never told apart: {', '.join(node.ended)})")
    for child in node.children:
        _tree_lines(child, indent + 1, actions, lines)


def tree_from_chains(chains: Sequence[Chain], sec: bool = False) -> PredictionTree:
    """Build the prediction tree of thesis §4.10 over ``chains`` (ESECs, or their SECs).

    Chains are told apart by whole columns: two columns are the same when all their rows
    (30 for an ESEC, 10 for a SEC) hold the same symbols. Names must be unique.
    """
    if not chains:
        raise ChainError("prediction tree: no chains given")
    names = [c.name for c in chains]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise ChainError(f"prediction tree: action name {dup!r} occurs more than once")
    mats = {}
    for c in chains:
        if c.sec and not sec:
            raise ChainError(f"chain {c.name!r}: is a SEC; the ESEC tree needs 30 rows")
        m = (sec_from_chain(c) if sec else c).matrix
        if m.shape[1] == 0:
            raise ChainError(f"chain {c.name!r}: has no columns")
        mats[c.name] = m
    # Column keys as bytes: comparing whole columns is comparing the keys.
    keys = {n: [m[:, j].tobytes() for j in range(m.shape[1])] for n, m in mats.items()}
    found: dict[str, ActionPrediction] = {}

    def split(depth: int, members: tuple[str, ...]) -> TreeNode:
        if depth >= 1 and len(members) == 1:
            name = members[0]
            n_cols = len(keys[name])
            found[name] = ActionPrediction(name, depth, n_cols, (1 - depth / n_cols) * 100, True)
            return TreeNode(depth, members)
        ended = tuple(n for n in members if len(keys[n]) == depth)
        for name in ended:
            twins = tuple(n for n in members if n != name)
            found[name] = ActionPrediction(name, depth, depth, 0.0, False, twins)
        groups: dict[bytes, list[str]] = {}
        for name in members:
            if len(keys[name]) > depth:
                groups.setdefault(keys[name][depth], []).append(name)
        children = tuple(split(depth + 1, tuple(g)) for g in groups.values())
        return TreeNode(depth, members, children, ended)

    root = split(0, tuple(names))
    return PredictionTree(root, {n: found[n] for n in names}, sec)
