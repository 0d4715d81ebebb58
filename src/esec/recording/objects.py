"""The vocabulary of the recording format: format string, declared roles, up axes (from
:mod:`esec.geometry`), and one object's declared fields."""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Final, Literal, Protocol, cast

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: The ``format`` string of version 1.
FORMAT: Final = "esec.recording/1"
Role = Literal["hand", "ground"]
#: The roles an object may be declared to have (``objects[].role``).
DECLARED_ROLES: Final[tuple[Role, ...]] = ("hand", "ground")

_LABEL: Final = re.compile(r"[a-z][a-z0-9_]*\Z")
_COLOR: Final = re.compile(r"#[0-9a-fA-F]{6}\Z")
_PLAIN_KEY: Final = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*\Z")
_GZIP_MAGIC: Final = b"\x1f\x8b"
_BOX_NAMES: Final = ("xmin", "ymin", "zmin", "xmax", "ymax", "zmax")
_PYTHON: Final = "<python>"
#: The largest finite float: a JSON integer above it is not a finite number.
_BIG: Final = sys.float_info.max




@dataclass(frozen=True, slots=True)
class ObjectInfo:
    """One object of a recording: its ``id``, declared ``role`` (``None`` where the file
    leaves it to inference), the ``parent`` it is a fragment of, and a display ``color``."""

    id: str
    role: Role | None = None
    parent: str | None = None
    color: str | None = None


class ObjectLike(Protocol):
    """What the relation and role rules read of an object (:class:`ObjectInfo` fits)."""

    @property
    def id(self) -> str: ...

    @property
    def role(self) -> str | None: ...

    @property
    def parent(self) -> str | None: ...


def objects_with_roles(
    objects: Sequence[ObjectLike], roles: Mapping[str, str] | None
) -> tuple[ObjectInfo, ...]:
    """``objects`` with the roles ``roles`` gives (role -> object id, as everywhere in esec)
    declared on them, an object that had one of those roles losing it: what the relations
    read of who the hand is (pairs with a declared hand may begin touching by arrival,
    ``esec.evidence``), so that a hand given as ``roles=`` and one declared in the
    recording give one chain. Roles other than hand and ground, and ids that are not
    objects, are left to the caller's check."""
    given = {oid: role for role, oid in (roles or {}).items() if role in DECLARED_ROLES}
    out = []
    for o in objects:
        role = given.get(o.id, None if (o.role in (roles or {})) else o.role)
        out.append(ObjectInfo(o.id, cast("Role | None", role), o.parent,
                              getattr(o, "color", None)))
    return tuple(out)
