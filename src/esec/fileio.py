"""Small I/O helpers: atomic writes that follow the umask, and progress reported through
callbacks (library code never prints; the command line decides how progress looks).

All-or-nothing writes: within :func:`all_or_nothing`, :func:`atomic_write_bytes` stages
each file as a temporary file beside its target and the block's end moves them all into
place; a block that raises removes what it staged (and the folders it made), so that a
command that fails half-way leaves no partial output.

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

__all__ = [
    "Progress",
    "ProgressCallback",
    "all_or_nothing",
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


@dataclass
class _Staged:
    """The writes of an :func:`all_or_nothing` block: (temporary file, target) pairs in
    write order and the folders made for them (outermost first)."""

    files: list[tuple[Path, Path]] = field(default_factory=list)
    folders: list[Path] = field(default_factory=list)


_STAGED: ContextVar[_Staged | None] = ContextVar("esec_staged", default=None)


def current_umask() -> int:
    """The process' umask (read by setting and restoring it: POSIX offers no getter)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _make_folders(folder: Path) -> list[Path]:
    """Make ``folder`` and its missing parents; the folders made, outermost first."""
    missing = []
    for p in (folder, *folder.parents):
        if p.is_dir():
            break
        missing.append(p)
    made = []
    for p in reversed(missing):
        p.mkdir(exist_ok=True)
        made.append(p)
    return made


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one,
    never a half-written file (write to a temporary file beside it, then rename). Missing
    folders above ``path`` are made. Within :func:`all_or_nothing` the rename waits for
    the end of the block.

    The file gets the mode an ordinary ``open(path, "w")`` would give it (0666 less the
    umask): ``mkstemp`` creates 0600, which would hide reports from colleagues."""
    target = Path(path)
    staged = _STAGED.get()
    made = _make_folders(target.parent)
    if staged is not None:
        staged.folders.extend(made)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~current_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        if staged is None:
            os.replace(tmp, target)
        else:
            staged.files.append((Path(tmp), target))
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def all_or_nothing() -> Iterator[None]:
    """Every :func:`atomic_write_bytes` of the block lands at the block's end, or, when
    the block raises, none does: its temporary files and the folders made for them are
    removed. A block inside another joins the outer one. A file written in the block
    cannot be read back in it (it is not in place yet)."""
    if _STAGED.get() is not None:
        yield
        return
    staged = _Staged()
    token = _STAGED.set(staged)
    try:
        yield
        for tmp, target in staged.files:
            os.replace(tmp, target)
    except BaseException:
        for tmp, _ in staged.files:
            tmp.unlink(missing_ok=True)
        for folder in reversed(staged.folders):
            with contextlib.suppress(OSError):
                folder.rmdir()  # only when empty: a file moved in stays
        raise
    finally:
        _STAGED.reset(token)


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
