"""Domain exceptions. Every error a user can cause is one of these, with a message that
names the file, the place in it and what was expected; the CLI prints it as one line and
exits with status 2."""

from __future__ import annotations

__all__ = [
    "ChainError",
    "DatasetError",
    "EsecError",
    "ParameterError",
    "RecordingError",
    "StudyError",
]


class EsecError(Exception):
    """Base of every error esec raises on purpose."""


class ParameterError(EsecError, ValueError):
    """A threshold or option has a value outside what it accepts."""


class RecordingError(EsecError, ValueError):
    """A recording is malformed. ``file`` and ``path`` say where (JSON path such as
    ``frames[17].objects.c2.box[3]``)."""

    def __init__(self, file: str, path: str, message: str) -> None:
        self.file = file
        self.path = path
        self.message = message
        where = f"{file}: {path}: " if path else f"{file}: "
        super().__init__(f"{where}{message}")


class ChainError(EsecError, ValueError):
    """A chain (matrix) is malformed or violates the ESEC rules."""


class DatasetError(EsecError, ValueError):
    """A data set folder cannot be used (empty, unlabelled recordings, ...)."""


class StudyError(EsecError, ValueError):
    """A study results file, scene folder or database cannot be used. ``file`` and
    ``line`` (1-based, 0 when the whole file is meant) say where."""

    def __init__(self, file: str, line: int, message: str) -> None:
        self.file = file
        self.line = line
        self.message = message
        where = f"{file}:{line}: " if line else f"{file}: "
        super().__init__(f"{where}{message}")
