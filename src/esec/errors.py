"""Domain exceptions. Every error a user can cause is one of these, with a message that
names the file, the place in it and what was expected; the CLI prints it as one line and
exits with status 2."""

from __future__ import annotations

import re
from typing import Final

__all__ = [
    "ChainError",
    "DatasetError",
    "EsecError",
    "LimitError",
    "ParameterError",
    "RecordingError",
    "SkippedFileWarning",
    "StudyError",
    "one_line",
    "shorten",
]

#: Control characters (a newline in an object id would split the error line) and lone
#: surrogates (not encodable: printing them ends in UnicodeEncodeError).
_UNPRINTABLE: Final = re.compile("[\x00-\x1f\x7f-\x9f\ud800-\udfff\u2028\u2029]")
_DEFAULT_MESSAGE_CHARS: Final = 120


def shorten(text: str, limit: int | None = None) -> str:
    """``text`` cut in the middle with ``...`` when longer than ``limit`` characters
    (default: the ``max_message_chars`` limit), keeping its start and its end."""
    n = _message_chars() if limit is None else limit
    if len(text) <= n:
        return text
    head = max(1, (n - 3) * 2 // 3)
    tail = max(1, n - 3 - head)
    return f"{text[:head]}...{text[-tail:]}"


def one_line(text: str, limit: int | None = None) -> str:
    """``text`` as one printable line: control characters and lone surrogates escaped
    (``\\n``, ``\\ud800``), then cut to ``limit`` (default eight times
    ``max_message_chars``: room for a long file name)."""
    clean = _UNPRINTABLE.sub(lambda m: m.group().encode("unicode_escape", "backslashreplace")
                             .decode("ascii"), text)
    return shorten(clean, 8 * _message_chars() if limit is None else limit)


def _message_chars() -> int:
    try:
        from esec.limits import current_limits

        return current_limits().max_message_chars
    except EsecError:  # a bad ESEC_LIMITS is reported by the reader that uses it
        return _DEFAULT_MESSAGE_CHARS


class EsecError(Exception):
    """Base of every error esec raises on purpose. Its text is always one printable line
    of bounded length (:func:`one_line`), whatever the input put into it."""

    def __str__(self) -> str:
        return one_line(super().__str__())


class ParameterError(EsecError, ValueError):
    """A threshold or option has a value outside what it accepts."""


class RecordingError(EsecError, ValueError):
    """A recording is malformed. ``file`` and ``path`` say where (JSON path such as
    ``frames[17].objects.c2.box[3]``)."""

    def __init__(self, file: str, path: str, message: str) -> None:
        self.file = file
        self.path = path
        self.message = message
        short = shorten(path)
        where = f"{file}: {short}: " if path else f"{file}: "
        super().__init__(f"{where}{message}")

    def __reduce__(self) -> tuple[type[RecordingError], tuple[str, str, str]]:
        # Rebuilt from its parts: an error raised in a worker process of a data set read
        # must reach the parent intact (the default reduce passes only the joined text).
        return type(self), (self.file, self.path, self.message)


class LimitError(RecordingError):
    """An input exceeds one of the named :class:`~esec.limits.Limits` (size, depth, digits,
    magnitude); the message names the limit and how to raise it."""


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

    def __reduce__(self) -> tuple[type[StudyError], tuple[str, int, str]]:
        return type(self), (self.file, self.line, self.message)


class SkippedFileWarning(UserWarning):
    """A file of a data set folder was left out because it is plainly not a recording
    (notes or another program's JSON beside the recordings); the message names it and
    why. The CLI prints it as one ``esec: warning:`` line."""
