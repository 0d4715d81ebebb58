"""The study's scenes: a folder of labelled recordings, one sub-folder per action.

A scene's id is its path relative to the folder (``chop/chop_000.json``). Action names
compare without case, spaces, underscores or hyphens, so ``Put on top`` is ``put_on_top``
(thesis Fig. 5.6 prints the display names). The training stage shows the first scene of
every action (thesis ch. 5: one example of each); the test stage shows the others, or all
of them when every action has a single scene.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path, PurePosixPath
from typing import Any, Final

from esec.errors import EsecError, StudyError
from esec.recording import Recording, dataset_paths, labelled_recording
from esec.viz.scene import scene_duration, scene_payload

__all__ = [
    "THESIS_ACTIONS",
    "Scene",
    "SceneCatalogue",
    "action_key",
    "display_name",
]

#: The ten actions of the study as thesis ch. 5 names them, in its order.
THESIS_ACTIONS: Final = (
    "Chop", "Cut", "Hide", "Uncover", "Put on top", "Take down", "Lay", "Push", "Shake",
    "Stir",
)
_FOLD: Final = re.compile(r"[\s_\-]+")


def action_key(name: str) -> str:
    """The form action names are compared in: lower case, no spaces, underscores or
    hyphens (``"Put on top"`` -> ``"putontop"``)."""
    return _FOLD.sub("", name).lower()


_DISPLAY: Final = {action_key(a): a for a in THESIS_ACTIONS}


def display_name(label: str) -> str:
    """The thesis' name of an action label (``put_on_top`` -> ``Put on top``); other
    labels read with spaces for underscores."""
    return _DISPLAY.get(action_key(label), label.replace("_", " ").capitalize())


@dataclass(frozen=True)
class Scene:
    """One recording of the study: ``id`` (relative path), its action ``label`` and
    ``duration`` in seconds (first to last frame)."""

    id: str
    label: str
    duration: float
    path: Path

    @property
    def key(self) -> str:
        return action_key(self.label)


class SceneCatalogue:
    """Every scene of a study folder, read once (sorted by id)."""

    def __init__(self, folder: str | Path) -> None:
        self.root = Path(folder)
        if not self.root.is_dir():
            raise StudyError(str(self.root), 0, "expected a folder of scene recordings")
        paths = dataset_paths(self.root)
        if not paths:
            raise StudyError(str(self.root), 0, "no recordings (*.json, *.json.gz) found")
        self._recordings: dict[str, Recording] = {}
        scenes = []
        for path in paths:
            rec = labelled_recording(path, self.root)
            sid = path.relative_to(self.root).as_posix()
            self._recordings[sid] = rec
            if rec.label is None:  # labelled_recording takes the folder name otherwise
                raise StudyError(str(path), 0, "no action label (field or folder name)")
            scenes.append(Scene(sid, rec.label, scene_duration(rec), path))
        self.scenes: tuple[Scene, ...] = tuple(sorted(scenes, key=lambda s: s.id))
        self._by_id = {s.id: s for s in self.scenes}

    @cached_property
    def actions(self) -> tuple[str, ...]:
        """Action labels present, in the thesis' order where known, then by name."""
        labels = {s.key: s.label for s in self.scenes}
        order = {action_key(a): i for i, a in enumerate(THESIS_ACTIONS)}
        return tuple(labels[k] for k in sorted(labels, key=lambda k: (order.get(k, 99), k)))

    def action(self, name: str) -> str | None:
        """The catalogue's label for an action name in any spelling, or ``None``."""
        key = action_key(name)
        for label in self.actions:
            if action_key(label) == key:
                return label
        return None

    def scene(self, sid: str) -> Scene:
        try:
            return self._by_id[sid]
        except KeyError:
            raise StudyError(str(self.root), 0, f"no scene {sid!r}") from None

    def recording(self, sid: str) -> Recording:
        self.scene(sid)
        return self._recordings[sid]

    def payload(self, sid: str) -> dict[str, Any]:
        """What the participant's page replays (no chain: the participant sees only the
        scene)."""
        return scene_payload(self.recording(sid))

    @cached_property
    def training(self) -> tuple[Scene, ...]:
        """One scene per action, in action order: the first of each."""
        first: dict[str, Scene] = {}
        for s in self.scenes:
            first.setdefault(s.key, s)
        return tuple(first[action_key(a)] for a in self.actions)

    @cached_property
    def test(self) -> tuple[Scene, ...]:
        shown = {s.id for s in self.training}
        rest = tuple(s for s in self.scenes if s.id not in shown)
        return rest or self.scenes

    def resolve(self, file: str, source: str = "", line: int = 0) -> Scene:
        """The scene whose path ends in the longest run of ``file``'s trailing components
        (``exp/chop/x.recording.json`` finds ``chop/x.recording.json``). No match, or a tie
        between scenes, is an error naming ``source`` and ``line``."""
        parts = PurePosixPath(file.replace("\\", "/")).parts
        best: list[Scene] = []
        best_n = 0
        for s in self.scenes:
            mine = PurePosixPath(s.id).parts
            n = 0
            while n < min(len(parts), len(mine)) and parts[-1 - n] == mine[-1 - n]:
                n += 1
            if n > best_n:
                best, best_n = [s], n
            elif n == best_n and n:
                best.append(s)
        if not best:
            raise StudyError(source, line, f"file {file!r} not found under {self.root}")
        if len(best) > 1:
            raise StudyError(
                source, line,
                f"file {file!r} matches {len(best)} scenes under {self.root} equally well "
                f"({', '.join(s.id for s in best[:3])})",
            )
        return best[0]


def check_scene_ids(catalogue: SceneCatalogue, ids: Sequence[str]) -> None:
    """Every id names a scene of the catalogue (a database made with other scenes fails
    here, not half way through an analysis)."""
    for sid in ids:
        try:
            catalogue.scene(sid)
        except EsecError:
            raise StudyError(
                str(catalogue.root), 0,
                f"the study refers to scene {sid!r}, which is not in this folder",
            ) from None
