"""Small I/O helpers: atomic writes that follow the umask, and progress reported through
callbacks (library code never prints; the command line decides how progress looks).

Progress protocol: a *progress callback* is ``callback(label, done, total)``, called with
``done`` from 0 up to ``total`` as work advances. Library functions take one as
``progress: ProgressCallback | None = None``. :class:`Progress` and :func:`progress` are
the helpers library loops use; when a function is given no callback they report to the
*ambient* callback installed with :func:`progress_to` (the command line installs its
terminal display there), and otherwise stay silent.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextvars import ContextVar
from pathlib import Path
from typing import TypeVar

__all__ = [
    "Progress",
    "ProgressCallback",
    "atomic_write_bytes",
    "atomic_write_text",
    "current_umask",
    "progress",
    "progress_to",
]

T = TypeVar("T")

#: ``callback(label, done, total)``: ``done`` of ``total`` steps of the work named ``label``.
ProgressCallback = Callable[[str, int, int], None]

_AMBIENT: ContextVar[ProgressCallback | None] = ContextVar("esec_progress", default=None)


def current_umask() -> int:
    """The process' umask (read by setting and restoring it: POSIX offers no getter)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one,
    never a half-written file (write to a temporary file beside it, then rename).

    The file gets the mode an ordinary ``open(path, "w")`` would give it (0666 less the
    umask): ``mkstemp`` creates 0600, which would hide reports from colleagues."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~current_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def progress_to(callback: ProgressCallback | None) -> Iterator[None]:
    """Within the block, :class:`Progress` objects made without a callback report to
    ``callback`` (``None``: silence)."""
    token = _AMBIENT.set(callback)
    try:
        yield
    finally:
        _AMBIENT.reset(token)


class Progress:
    """Counts ``done`` of ``total`` steps and reports each step to ``callback`` (or to the
    ambient callback of :func:`progress_to`; silent when there is none)."""

    def __init__(self, total: int, label: str, callback: ProgressCallback | None = None
                 ) -> None:
        self.total = total
        self.label = label
        self.callback = callback if callback is not None else _AMBIENT.get()
        self.done = 0
        if self.callback is not None:
            self.callback(label, 0, total)

    @property
    def enabled(self) -> bool:
        return self.callback is not None

    def advance(self, n: int = 1) -> None:
        self.done += n
        if self.callback is not None:
            self.callback(self.label, self.done, self.total)

    def close(self) -> None:
        """Nothing to undo: the receiver of the callback owns the display."""


def progress(items: Iterable[T], total: int, label: str,
             callback: ProgressCallback | None = None) -> Iterator[T]:
    """Iterate ``items``, reporting ``label, i, total`` after each."""
    bar = Progress(total, label, callback)
    try:
        for item in items:
            yield item
            bar.advance()
    finally:
        bar.close()
