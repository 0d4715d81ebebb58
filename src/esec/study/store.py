"""The study's SQLite database: participants, their scene order, and every trial.

Each call opens its own connection and commits before it returns, so an answer is on disk
when the server answers the request that carried it (a crash or a closed tab loses
nothing). A participant's test order is drawn once, from a generator seeded by the
participant id (the same id always gets the same order), and stored.
"""

from __future__ import annotations

import hashlib
import random
import sqlite3
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Final

from esec.errors import StudyError
from esec.study.results import Trial, check_participant_id
from esec.study.scenes import action_key

__all__ = ["Progress", "StudyStore", "order_for"]

_SCHEMA: Final = """
CREATE TABLE IF NOT EXISTS participants (
    id TEXT PRIMARY KEY,
    created REAL NOT NULL,
    training_done INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS plan (
    participant TEXT NOT NULL REFERENCES participants(id),
    stage TEXT NOT NULL CHECK (stage IN ('training', 'test')),
    position INTEGER NOT NULL,
    scene TEXT NOT NULL,
    action TEXT NOT NULL,
    PRIMARY KEY (participant, stage, position)
);
CREATE TABLE IF NOT EXISTS trials (
    participant TEXT NOT NULL REFERENCES participants(id),
    position INTEGER NOT NULL,
    scene TEXT NOT NULL,
    action TEXT NOT NULL,
    guess TEXT NOT NULL,
    time REAL NOT NULL,
    recorded REAL NOT NULL,
    PRIMARY KEY (participant, position)
);
"""


def order_for(participant: str, items: Sequence[str]) -> list[str]:
    """``items`` in the order of ``participant``: a shuffle seeded by the id's hash."""
    seed = int.from_bytes(hashlib.sha256(participant.encode("utf-8")).digest()[:8], "big")
    out = list(items)
    random.Random(seed).shuffle(out)
    return out


@dataclass(frozen=True)
class Progress:
    """Where one participant is: training scenes seen, test trials answered (of how many),
    and how many of those answers were right."""

    participant: str
    training_done: int
    training_total: int
    trials_done: int
    trials_total: int
    correct: int

    @property
    def stage(self) -> str:
        if self.training_done < self.training_total:
            return "training"
        return "test" if self.trials_done < self.trials_total else "done"


class StudyStore:
    """The database at ``path`` (created with its tables when missing)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            with self._connect() as con:
                con.executescript(_SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise StudyError(str(self.path), 0, f"not a usable SQLite database: {exc}") from None

    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        con = sqlite3.connect(self.path, timeout=10.0)
        try:
            con.execute("PRAGMA foreign_keys = ON")
            with con:  # commits on success, rolls back on error
                yield con
        finally:
            con.close()

    def participants(self) -> list[str]:
        with self._connect() as con:
            return [r[0] for r in con.execute("SELECT id FROM participants ORDER BY created, id")]

    def new_participant_id(self) -> str:
        """The next free id of the form ``p001``."""
        taken = set(self.participants())
        n = len(taken) + 1
        while f"p{n:03d}" in taken:
            n += 1
        return f"p{n:03d}"

    def add_participant(
        self, pid: str, training: Sequence[tuple[str, str]], test: Sequence[tuple[str, str]]
    ) -> bool:
        """Register ``pid`` with its training scenes (in the given order) and its test
        scenes (shuffled by :func:`order_for`); ``(scene id, action)`` pairs. Returns
        ``False`` (and changes nothing) when ``pid`` exists already."""
        check_participant_id(pid)
        action = dict(test)
        order = order_for(pid, [sid for sid, _ in test])
        with self._connect() as con:
            if con.execute("SELECT 1 FROM participants WHERE id = ?", (pid,)).fetchone():
                return False
            con.execute("INSERT INTO participants (id, created) VALUES (?, ?)",
                        (pid, time.time()))
            con.executemany(
                "INSERT INTO plan VALUES (?, 'training', ?, ?, ?)",
                [(pid, i, sid, a) for i, (sid, a) in enumerate(training)],
            )
            con.executemany(
                "INSERT INTO plan VALUES (?, 'test', ?, ?, ?)",
                [(pid, i, sid, action[sid]) for i, sid in enumerate(order)],
            )
        return True

    def _require(self, con: sqlite3.Connection, pid: str) -> int:
        row = con.execute("SELECT training_done FROM participants WHERE id = ?",
                          (pid,)).fetchone()
        if row is None:
            raise StudyError(str(self.path), 0, f"no participant {pid!r}")
        return int(row[0])

    def plan(self, pid: str, stage: str) -> list[tuple[str, str]]:
        """The ``(scene, action)`` sequence of one stage of ``pid``."""
        with self._connect() as con:
            self._require(con, pid)
            return [(r[0], r[1]) for r in con.execute(
                "SELECT scene, action FROM plan WHERE participant = ? AND stage = ? "
                "ORDER BY position", (pid, stage))]

    def progress(self, pid: str) -> Progress:
        with self._connect() as con:
            done = self._require(con, pid)
            return self._progress(con, pid, done)

    def _progress(self, con: sqlite3.Connection, pid: str, done: int) -> Progress:
        counts = dict(con.execute(
            "SELECT stage, COUNT(*) FROM plan WHERE participant = ? GROUP BY stage", (pid,)))
        rows = con.execute("SELECT action, guess FROM trials WHERE participant = ?",
                           (pid,)).fetchall()
        correct = sum(action_key(a) == action_key(g) for a, g in rows)
        return Progress(pid, done, int(counts.get("training", 0)), len(rows),
                        int(counts.get("test", 0)), correct)

    def all_progress(self) -> list[Progress]:
        with self._connect() as con:
            rows = con.execute(
                "SELECT id, training_done FROM participants ORDER BY created, id").fetchall()
            return [self._progress(con, pid, int(done)) for pid, done in rows]

    def mark_training(self, pid: str, position: int) -> Progress:
        """Training scene ``position`` has been shown. Showing the same one again (a reload)
        changes nothing; skipping ahead is an error."""
        with self._connect() as con:
            done = self._require(con, pid)
            prog = self._progress(con, pid, done)
            if position == done - 1:
                return prog
            if position != done or done >= prog.training_total:
                raise StudyError(str(self.path), 0,
                                 f"{pid}: training scene {position} is not the next one ({done})")
            con.execute("UPDATE participants SET training_done = ? WHERE id = ?",
                        (done + 1, pid))
            return self._progress(con, pid, done + 1)

    def record_trial(self, pid: str, position: int, guess: str, seconds: float) -> Trial:
        """Store the answer to test trial ``position``, which must be the next one. The
        same answer sent twice (a retried request) is stored once."""
        with self._connect() as con:
            done = self._require(con, pid)
            prog = self._progress(con, pid, done)
            if prog.stage == "training":
                raise StudyError(str(self.path), 0, f"{pid}: training is not finished")
            old = con.execute(
                "SELECT scene, action, guess, time FROM trials WHERE participant = ? AND "
                "position = ?", (pid, position)).fetchone()
            if old is not None:
                if old[2] == guess and abs(float(old[3]) - seconds) < 1e-9:
                    return Trial(pid, position, old[0], old[1], old[2], float(old[3]))
                raise StudyError(str(self.path), 0,
                                 f"{pid}: trial {position} is answered already")
            if position != prog.trials_done:
                raise StudyError(str(self.path), 0,
                                 f"{pid}: trial {position} is not the next one "
                                 f"({prog.trials_done})")
            row = con.execute(
                "SELECT scene, action FROM plan WHERE participant = ? AND stage = 'test' AND "
                "position = ?", (pid, position)).fetchone()
            if row is None:
                raise StudyError(str(self.path), 0, f"{pid}: no test trial {position}")
            con.execute("INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?)",
                        (pid, position, row[0], row[1], guess, seconds, time.time()))
            return Trial(pid, position, row[0], row[1], guess, seconds)

    def trials(self, pid: str | None = None) -> list[Trial]:
        """Every stored trial (of ``pid``), by participant and position."""
        with self._connect() as con:
            q = "SELECT participant, position, scene, action, guess, time FROM trials"
            args: tuple[str, ...] = ()
            if pid is not None:
                q += " WHERE participant = ?"
                args = (pid,)
            rows = con.execute(q + " ORDER BY participant, position", args).fetchall()
        return [Trial(r[0], int(r[1]), r[2], r[3], r[4], float(r[5])) for r in rows]

    def import_trials(self, trials: Sequence[Trial]) -> int:
        """Add trials read from results files (participants created as needed, their plan
        being the imported order). A participant already in the database is an error."""
        by: dict[str, list[Trial]] = {}
        for t in trials:
            by.setdefault(t.participant, []).append(t)
        with self._connect() as con:
            for pid, ts in by.items():
                if con.execute("SELECT 1 FROM participants WHERE id = ?", (pid,)).fetchone():
                    raise StudyError(str(self.path), 0, f"participant {pid!r} exists already")
                con.execute("INSERT INTO participants (id, created) VALUES (?, ?)",
                            (pid, time.time()))
                for i, t in enumerate(sorted(ts, key=lambda t: t.index)):
                    con.execute("INSERT INTO plan VALUES (?, 'test', ?, ?, ?)",
                                (pid, i, t.scene, t.action))
                    con.execute("INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?)",
                                (pid, i, t.scene, t.action, t.guess, t.time, time.time()))
        return sum(len(v) for v in by.values())
