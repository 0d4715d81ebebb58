"""Fundamental objects: who is the Hand, the Ground and objects 1, 2, 3 (thesis §4.3, Table 1).

Hand and Ground are taken from the recording (``role``) or inferred; objects 1, 2 and 3 obtain
their role during the action, causally (from past and present frames only), so that the
batch and the streaming paths assign the same roles at the same frames.

The rule for *when* an object becomes fundamental is read off the ten matrices of thesis
ch. 5 (Fig. 5.19-5.28), see ``docs/spec-notes.md`` "Roles and chains":

* object 1 is the first object the Hand touches;
* an object becomes the next fundamental object (2, then 3) at the first frame at which it
  touches an already fundamental object other than the Ground (the Hand, 1 or 2);
* a visible fragment of a destroyed fundamental object takes the next free role at the first
  frame it is visible (the largest box first);
* ties in one frame: objects touching the Hand first, then the order of the recording;
* every other object is a distractor.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Final

import numpy as np
import numpy.typing as npt

from esec.errors import ChainError
from esec.recording.objects import ObjectLike
from esec.symbols import Symbol

__all__ = [
    "FUNDAMENTAL",
    "RoleAssignment",
    "RoleTracker",
    "declared_roles_from_objects",
    "ground_from_frame",
    "hand_from_sequence",
    "pair_lookup",
    "parent_indices",
    "roles_from_relations",
]

#: The roles an object obtains during the action, in the order they are handed out.
FUNDAMENTAL: Final = ("1", "2", "3")

Codes = npt.NDArray[np.int8]
Bools = npt.NDArray[np.bool_]
Floats = npt.NDArray[np.float64]



@dataclass(frozen=True)
class RoleAssignment:
    """Which object (index into the recording's objects) holds which role, since when.

    ``starts[r]`` is the first frame at which role ``r`` ("hand", "ground", "1", "2", "3")
    is defined (Hand and Ground from frame 0); ``how[r]`` says how the role was decided.
    """

    ids: tuple[str, ...]
    objects: Mapping[str, int] = field(default_factory=dict)
    starts: Mapping[str, int] = field(default_factory=dict)
    how: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", dict(self.objects))
        object.__setattr__(self, "starts", dict(self.starts))
        object.__setattr__(self, "how", dict(self.how))

    def index(self, role: str) -> int | None:
        return self.objects.get(role)

    def as_ids(self) -> dict[str, str | None]:
        """``{"hand": id, "ground": id, "1": id, "2": id, "3": id}`` (``None`` if unset)."""
        return {
            r: (self.ids[self.objects[r]] if r in self.objects else None)
            for r in ("hand", "ground", *FUNDAMENTAL)
        }

    def describe(self) -> str:
        """One line per role: id, first frame and how it was decided."""
        lines = []
        for r in ("hand", "ground", *FUNDAMENTAL):
            if r in self.objects:
                lines.append(
                    f"{r:>6}: {self.ids[self.objects[r]]} (from frame {self.starts.get(r, 0)};"
                    f" {self.how.get(r, '')})"
                )
            else:
                lines.append(f"{r:>6}: - ({self.how.get(r, 'no object obtained this role')})")
        return "\n".join(lines)


def pair_lookup(n: int) -> npt.NDArray[np.intp]:
    """``(n, n)`` matrix of pair indices: entry ``[i, j]`` is the column of pair
    ``(min(i, j), max(i, j))`` in the ``i < j`` order of ``relations.pair_indices``; the
    diagonal is -1."""
    lut = np.full((n, n), -1, dtype=np.intp)
    ii, jj = np.triu_indices(n, 1)
    k = np.arange(ii.size, dtype=np.intp)
    lut[ii, jj] = k
    lut[jj, ii] = k
    return lut


def declared_roles_from_objects(
    objects: Sequence[ObjectLike], source: str = "<recording>"
) -> tuple[int | None, int | None]:
    """Indices of the objects declared ``role: hand`` and ``role: ground`` (or ``None``)."""
    hand: int | None = None
    ground: int | None = None
    for k, obj in enumerate(objects):
        if obj.role == "hand":
            if hand is not None:
                raise ChainError(f"{source}: objects[{k}].role: a second hand ({obj.id!r})")
            hand = k
        elif obj.role == "ground":
            if ground is not None:
                raise ChainError(f"{source}: objects[{k}].role: a second ground ({obj.id!r})")
            ground = k
    return hand, ground


def _touch_matrix(touch: Codes, n: int) -> Bools:
    """``(n, n)`` symmetric boolean matrix of the pairs touching in one frame."""
    m = np.zeros((n, n), dtype=np.bool_)
    ii, jj = np.triu_indices(n, 1)
    t = np.asarray(touch) == Symbol.T
    m[ii[t], jj[t]] = True
    m[jj[t], ii[t]] = True
    return m


def ground_from_frame(
    boxes: Floats, visible: Bools, touch: Codes, exclude: int | None = None
) -> tuple[int | None, str]:
    """Infer the Ground from one frame (the first) of canonical boxes (axis 2 up).

    Thesis Table 1: "the object which supports all other objects except the hand". Score:
    the number of visible objects touching it whose centre is above its top face; ties by the
    largest footprint (x-y area), then the lowest top face. Only the first frame is used so
    that the streaming builder can infer it as the batch path does.
    """
    b = np.asarray(boxes, dtype=np.float64)
    vis = np.asarray(visible, dtype=np.bool_).copy()
    n = b.shape[0]
    if exclude is not None:
        vis[exclude] = False
    candidates = np.flatnonzero(vis)
    if candidates.size == 0:
        return None, ("no visible object besides the hand in the first frame" if exclude
                      is not None else "no visible object in the first frame")
    tm = _touch_matrix(touch, n)
    centre_z = 0.5 * (b[:, 2] + b[:, 5])
    # supported[g, o]: o touches g and rests above g's top face.
    supported = tm & (centre_z[None, :] > b[:, 5][:, None]) & vis[None, :]
    if exclude is not None:
        supported[:, exclude] = False
    count = supported.sum(axis=1)
    area = (b[:, 3] - b[:, 0]) * (b[:, 4] - b[:, 1])
    order = sorted(
        (int(c) for c in candidates),
        key=lambda c: (-int(count[c]), -float(area[c]), float(b[c, 5]), c),
    )
    g = order[0]
    return g, (
        f"inferred: supports {int(count[g])} object(s) in the first frame, footprint "
        f"{float(area[g]):.3g} m^2 (largest support, then largest footprint)"
    )


def hand_from_sequence(
    boxes: Floats, visible: Bools, touch: Codes, exclude: int | None = None
) -> tuple[int | None, str]:
    """Infer the Hand from a whole recording (batch only).

    Thesis Table 1: "not touching anything at the beginning and at the end of the action; it
    touches at least one object during an action". Among the objects that satisfy this (at
    their first and last visible frame), the one whose box centre travels the longest path
    is the Hand; if none satisfies it, the one that travels most.
    """
    b = np.asarray(boxes, dtype=np.float64)
    vis = np.asarray(visible, dtype=np.bool_)
    t = np.asarray(touch) == Symbol.T
    n_frames, n = vis.shape
    if n < 2 or n_frames == 0:
        return None, "fewer than two objects: no hand"
    ii, jj = np.triu_indices(n, 1)
    # touching[f, o]: o touches some object in frame f.
    touching = np.zeros((n_frames, n), dtype=np.bool_)
    np.logical_or.at(touching.T, ii, t.T)
    np.logical_or.at(touching.T, jj, t.T)
    centres = 0.5 * (b[..., :3] + b[..., 3:])
    step = np.linalg.norm(np.diff(centres, axis=0), axis=-1)
    path = np.nansum(np.where(vis[1:] & vis[:-1], step, 0.0), axis=0)
    ok = np.zeros(n, dtype=np.bool_)
    for o in range(n):
        seen = np.flatnonzero(vis[:, o])
        if seen.size == 0 or o == exclude:
            continue
        ok[o] = (
            not touching[seen[0], o] and not touching[seen[-1], o] and bool(touching[:, o].any())
        )
    pool = np.flatnonzero(ok)
    rule = "free at its first and last frame, touches something, travels most"
    if pool.size == 0:
        pool = np.array([o for o in range(n) if o != exclude and vis[:, o].any()], dtype=np.intp)
        rule = "no object is free at start and end and touches something; travels most"
        if pool.size == 0:
            return None, "no candidate for the hand"
    h = int(pool[np.argmax(path[pool])])
    return h, f"inferred: {rule} ({float(path[h]):.3g} m)"


class RoleTracker:
    """Incremental assignment of objects 1, 2, 3 (causal: one frame at a time).

    ``step(f, touch, visible, volume)`` takes the touch codes ``(P,)`` of all pairs, the
    visibility ``(N,)`` and the box volumes ``(N,)`` of frame ``f`` and returns the roles
    handed out in this frame as ``[(role, object index), ...]``.
    """

    def __init__(
        self,
        ids: Sequence[str],
        parents: Sequence[int | None],
        hand: int | None,
        ground: int | None,
    ) -> None:
        self.ids = tuple(ids)
        self.n = len(self.ids)
        self.hand = hand
        self.ground = ground
        self.parents = tuple(parents)
        self.assigned: list[int] = []
        self.starts: list[int] = []
        self.how: list[str] = []
        self._seen = np.zeros(self.n, dtype=np.bool_)
        self._prev_touch: Codes | None = None
        self._prev_visible: Bools | None = None
        self._has_role = np.zeros(self.n, dtype=np.bool_)
        for k in (hand, ground):
            if k is not None:
                self._has_role[k] = True

    @property
    def full(self) -> bool:
        return len(self.assigned) >= len(FUNDAMENTAL)

    def _give(self, obj: int, f: int, how: str, out: list[tuple[str, int]]) -> None:
        role = FUNDAMENTAL[len(self.assigned)]
        self.assigned.append(obj)
        self.starts.append(f)
        self.how.append(how)
        self._has_role[obj] = True
        out.append((role, obj))

    def step(self, f: int, touch: Codes, visible: Bools, volume: Floats) -> list[tuple[str, int]]:
        out: list[tuple[str, int]] = []
        vis = np.asarray(visible, dtype=np.bool_)
        first_visible = vis & ~self._seen
        self._seen |= vis
        if self.hand is None or self.full:
            return out
        # Nothing can change unless touch or visibility changed since the last frame.
        if (
            self._prev_touch is not None
            and self._prev_visible is not None
            and not first_visible.any()
            and np.array_equal(self._prev_touch, touch)
            and np.array_equal(self._prev_visible, vis)
        ):
            return out
        self._prev_touch = np.array(touch, dtype=np.int8, copy=True)
        self._prev_visible = vis.copy()
        # Fragment rule (chop/cut, Fig. 5.19/5.20): a fragment of a destroyed fundamental
        # object takes the next free role at its first visible frame, largest box first.
        frags = [
            int(k) for k in np.flatnonzero(first_visible & ~self._has_role)
            if self.parents[k] is not None and self.parents[k] in self.assigned
        ]
        frags.sort(key=lambda k: (-float(np.nan_to_num(volume[k], nan=-1.0)), k))
        for frag in frags:
            if self.full:
                return out
            parent = self.parents[frag]
            assert parent is not None
            self._give(
                frag, f,
                f"fragment of {self.ids[parent]} (role {FUNDAMENTAL[self.assigned.index(parent)]}),"
                f" visible first at frame {f}" + (" (largest box)" if len(frags) > 1 else ""),
                out,
            )
        # Touch rule: touching the Hand or an object with role 1/2 (not the Ground); repeated
        # within the frame so that a chain of contacts (take down, Fig. 5.24) engages at once.
        tm = _touch_matrix(touch, self.n)
        free = vis & ~self._has_role
        while not self.full:
            cand = np.flatnonzero(tm[:, self.hand] & free)
            via = "the hand"
            if cand.size == 0:
                if not self.assigned:
                    break
                cand = np.flatnonzero(tm[:, self.assigned].any(axis=1) & free)
                if cand.size == 0:
                    break
                partner = next(e for e in self.assigned if tm[cand[0], e])
                via = f"{self.ids[partner]} (role {FUNDAMENTAL[self.assigned.index(partner)]})"
            k = int(cand[0])
            tie = " (first of several, recording order)" if cand.size > 1 else ""
            self._give(k, f, f"touches {via} at frame {f}{tie}", out)
            free[k] = False
        return out

    def assignment(self, ground_how: str = "", hand_how: str = "") -> RoleAssignment:
        objects: dict[str, int] = {}
        starts: dict[str, int] = {}
        how: dict[str, str] = {}
        if self.hand is not None:
            objects["hand"], starts["hand"], how["hand"] = self.hand, 0, hand_how
        else:
            how["hand"] = hand_how or "no hand"
        if self.ground is not None:
            objects["ground"], starts["ground"], how["ground"] = self.ground, 0, ground_how
        else:
            how["ground"] = ground_how or "no ground"
        for r, o, s, h in zip(FUNDAMENTAL, self.assigned, self.starts, self.how, strict=False):
            objects[r], starts[r], how[r] = o, s, h
        return RoleAssignment(self.ids, objects, starts, how)


def parent_indices(objects: Sequence[ObjectLike]) -> list[int | None]:
    """Index of each object's ``parent`` (``None`` for none or an unknown id)."""
    index = {o.id: k for k, o in enumerate(objects)}
    return [index.get(o.parent) if o.parent is not None else None for o in objects]


def roles_from_relations(
    objects: Sequence[ObjectLike],
    touch: Codes,
    visible: Bools,
    volumes: Floats,
    hand: int | None,
    ground: int | None,
    hand_how: str = "declared",
    ground_how: str = "declared",
) -> RoleAssignment:
    """Batch role assignment over ``touch (F, P)``, ``visible (F, N)``, ``volumes (F, N)``.

    Runs the causal :class:`RoleTracker` over the frames; frames where neither touch nor
    visibility changes are skipped by the tracker, and it stops once 1, 2, 3 are given.
    """
    t = np.asarray(touch, dtype=np.int8)
    vis = np.asarray(visible, dtype=np.bool_)
    vol = np.asarray(volumes, dtype=np.float64)
    tracker = RoleTracker([o.id for o in objects], parent_indices(objects), hand, ground)
    if t.shape[0]:
        changed = np.ones(t.shape[0], dtype=np.bool_)
        changed[1:] = np.any(t[1:] != t[:-1], axis=1) | np.any(vis[1:] != vis[:-1], axis=1)
        for f in np.flatnonzero(changed):
            tracker.step(int(f), t[f], vis[f], vol[f])
            if tracker.full:
                break
    return tracker.assignment(ground_how=ground_how, hand_how=hand_how)
