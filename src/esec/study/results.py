"""Study results in the thesis' file format (thesis ch. 5, Fig. 5.6).

One file per participant (the participant id is the file's stem), one line per trial::

    ANSWER: correct: yes, time: 13.827798, guess: Chop, action: Chop, file: exp/chop/x.json

(the thesis' file is ``exp/chop/2018-07-06_15-46-16.recording.json``). ``time`` is the
reaction time in seconds from the start of the scene; ``file`` is found under the scene
folder by its longest matching path tail. Blank lines are skipped; any
other line that is not such an answer is an error naming the file and the line.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

from esec.errors import StudyError
from esec.fileio import atomic_write_text
from esec.study.scenes import SceneCatalogue, action_key, display_name

__all__ = [
    "PARTICIPANT_ID",
    "Trial",
    "check_participant_id",
    "format_line",
    "parse_line",
    "read_results",
    "read_results_dir",
    "write_results_dir",
]

_LINE: Final = re.compile(
    r"^ANSWER:\s*correct:\s*(?P<correct>\S+?)\s*,\s*time:\s*(?P<time>[^,]+?)\s*,"
    r"\s*guess:\s*(?P<guess>[^,]+?)\s*,\s*action:\s*(?P<action>[^,]+?)\s*,"
    r"\s*file:\s*(?P<file>.+?)\s*$"
)
#: What a participant id may be: it becomes a file name.
PARTICIPANT_ID: Final = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


def check_participant_id(pid: str, source: str = "participant id") -> str:
    if not PARTICIPANT_ID.match(pid) or pid.endswith("."):
        raise StudyError(
            source, 0,
            f"participant id {pid!r}: expected 1-64 letters, digits, '_', '-' or '.', "
            "starting with a letter or digit",
        )
    return pid


@dataclass(frozen=True)
class Trial:
    """One answer: the ``index``-th test trial (0-based) of ``participant`` on ``scene``
    (a scene id), the true ``action`` and the ``guess`` (catalogue labels), the reaction
    ``time`` in seconds, and whether the guess was right."""

    participant: str
    index: int
    scene: str
    action: str
    guess: str
    time: float

    @property
    def correct(self) -> bool:
        return action_key(self.guess) == action_key(self.action)


def format_line(trial: Trial) -> str:
    """The Fig. 5.6 line of a trial (display names, time with six decimals)."""
    return (
        f"ANSWER: correct: {'yes' if trial.correct else 'no'}, time: {trial.time:.6f}, "
        f"guess: {display_name(trial.guess)}, action: {display_name(trial.action)}, "
        f"file: {trial.scene}"
    )


def parse_line(
    text: str, catalogue: SceneCatalogue, participant: str, index: int,
    source: str = "<results>", line: int = 0,
) -> Trial:
    """One Fig. 5.6 line as a :class:`Trial` of ``catalogue``'s scenes."""
    m = _LINE.match(text.strip())
    if m is None:
        raise StudyError(
            source, line,
            "expected 'ANSWER: correct: yes|no, time: SECONDS, guess: ACTION, action: "
            f"ACTION, file: PATH', got {text.strip()[:80]!r}",
        )
    correct = m["correct"].lower()
    if correct not in ("yes", "no"):
        raise StudyError(source, line, f"correct: expected yes or no, got {m['correct']!r}")
    try:
        time = float(m["time"])
    except ValueError:
        time = math.nan
    if not math.isfinite(time) or time < 0:
        raise StudyError(source, line, f"time: expected seconds >= 0, got {m['time']!r}")
    names = {}
    for field in ("guess", "action"):
        label = catalogue.action(m[field])
        if label is None:
            raise StudyError(
                source, line,
                f"{field}: unknown action {m[field]!r}; the scenes have "
                f"{', '.join(display_name(a) for a in catalogue.actions)}",
            )
        names[field] = label
    scene = catalogue.resolve(m["file"], source, line)
    if scene.key != action_key(names["action"]):
        raise StudyError(
            source, line,
            f"action: {m['action']!r}, but {scene.id} is a {display_name(scene.label)} scene",
        )
    trial = Trial(participant, index, scene.id, names["action"], names["guess"], time)
    if trial.correct != (correct == "yes"):
        raise StudyError(
            source, line,
            f"correct: {correct}, but the guess {m['guess']!r} and the action "
            f"{m['action']!r} {'agree' if trial.correct else 'differ'}",
        )
    return trial


def read_results(path: str | Path, catalogue: SceneCatalogue) -> list[Trial]:
    """The trials of one participant's file (participant id = the file's stem)."""
    p = Path(path)
    pid = check_participant_id(p.stem, str(p))
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(str(p), 0, f"cannot read: {exc}") from None
    trials: list[Trial] = []
    for n, raw in enumerate(text.splitlines(), start=1):
        if raw.strip():
            trials.append(parse_line(raw, catalogue, pid, len(trials), str(p), n))
    return trials


def read_results_dir(folder: str | Path, catalogue: SceneCatalogue) -> list[Trial]:
    """Every participant's trials of a results folder (each regular, non-hidden file is a
    participant), in participant then trial order."""
    root = Path(folder)
    if not root.is_dir():
        raise StudyError(str(root), 0, "expected a folder of results files, one per participant")
    files = sorted(p for p in root.iterdir() if p.is_file() and not p.name.startswith("."))
    if not files:
        raise StudyError(str(root), 0, "no results files in it")
    trials: list[Trial] = []
    for f in files:
        trials.extend(read_results(f, catalogue))
    return trials


def write_results_dir(folder: str | Path, trials: Iterable[Trial]) -> list[Path]:
    """One ``<participant>.txt`` per participant, trials in index order; each file is
    written whole or not at all."""
    by: dict[str, list[Trial]] = {}
    for t in trials:
        by.setdefault(t.participant, []).append(t)
    root = Path(folder)
    if root.exists() and not root.is_dir():
        raise StudyError(str(root), 0, "expected a folder for the results, found a file")
    root.mkdir(parents=True, exist_ok=True)
    out = []
    for pid in sorted(by):
        lines = [format_line(t) for t in sorted(by[pid], key=lambda t: t.index)]
        path = root / f"{check_participant_id(pid)}.txt"
        atomic_write_text(path, "\n".join(lines) + "\n")
        out.append(path)
    return out


def by_participant(trials: Sequence[Trial]) -> Mapping[str, list[Trial]]:
    out: dict[str, list[Trial]] = {}
    for t in trials:
        out.setdefault(t.participant, []).append(t)
    return out
