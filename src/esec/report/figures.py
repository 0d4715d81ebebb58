"""Writing matplotlib figures: the file format follows the file name's extension.

PNG, PDF and SVG are written; any other extension is refused with one clear error before
anything is drawn (a ``.pdf`` that holds PNG bytes helps nobody).
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

from esec.errors import ParameterError
from esec.fileio import atomic_write_bytes

__all__ = ["FIGURE_FORMATS", "figure_format", "pyplot", "save_figure"]

#: Extension (lower case, without the dot) -> matplotlib format name.
FIGURE_FORMATS: dict[str, str] = {"png": "png", "pdf": "pdf", "svg": "svg"}


def figure_format(path: str | os.PathLike[str], option: str = "") -> str:
    """The format of the figure file ``path`` by its extension; a ``ParameterError``
    naming ``option`` (or the file) for any other extension."""
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    if ext not in FIGURE_FORMATS:
        where = f"{option} {p}" if option else str(p)
        got = f"'.{ext}'" if ext else "no extension"
        raise ParameterError(
            f"{where}: cannot write a figure with {got}; expected a file name ending in "
            f"{', '.join('.' + e for e in FIGURE_FORMATS)}"
        )
    return FIGURE_FORMATS[ext]


def pyplot() -> Any:
    """matplotlib's pyplot on the file-only Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: int = 100,
                tight: bool = True) -> None:
    """Write ``fig`` to ``path`` in the format of its extension (atomically; the file
    follows the umask). SVG and PDF embed no creation date, so the same figure gives the
    same bytes."""
    fmt = figure_format(path)
    buf = io.BytesIO()
    metadata: dict[str, Any] = {}
    if fmt == "svg":
        metadata = {"Date": None}
    elif fmt == "pdf":
        metadata = {"CreationDate": None}
    fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata,
                **({"bbox_inches": "tight"} if tight else {}))
    atomic_write_bytes(path, buf.getvalue())
