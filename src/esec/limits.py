"""Named limits of every reader: how much input, how deep, how long and how large a number
esec accepts before it refuses a file with one clear error line.

Hostile or broken files (a gzip bomb, a 5,000-digit integer, JSON nested 5,000 deep, a
coordinate of 1.8e308 m) must end in an error naming the file and the place, never in a
traceback, a memory blow-up or arithmetic on infinities. Each bound is a field of
:class:`Limits` with a default meant for real recordings; a user with a larger data set
raises it in Python (``read_recording(path, limits=Limits(max_bytes=2**31))`` or
``with using_limits(max_bytes=2**31): ...``) or on the command line through the
environment: ``ESEC_LIMITS="max_bytes=2e9,max_depth=200" esec validate big.json``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, fields, replace
from typing import Any, Final, cast

from esec.errors import ParameterError

__all__ = [
    "ENV_VAR",
    "Limits",
    "current_limits",
    "limits_from_text",
    "raise_hint",
    "using_limits",
]

#: The environment variable read for the command line's limits.
ENV_VAR: Final = "ESEC_LIMITS"


@dataclass(frozen=True, slots=True)
class Limits:
    """Bounds on input, each with the reason for its default.

    ``max_bytes``: bytes of one input file after decompression (256 MiB: a recording of 20
    objects over an hour at 30 fps is about 30 MB of JSON). ``max_depth``: nesting of JSON
    arrays and objects (a recording needs 7 levels; producers' extra metadata rarely more
    than a few). ``max_number_chars``: characters of one number literal (a float needs at
    most 25). ``max_coordinate``: |coordinate| in metres (1e6 m: a thousand kilometres, far
    beyond any manipulation scene; larger values are a unit mistake or garbage and would
    overflow in squared distances). ``max_time``: |t| in seconds (1e10 s: Unix time in
    seconds still fits). ``max_fps``: frames per second (2000: the fastest motion-capture
    rates; the windows of the method are seconds, so the stream's buffers grow with fps).
    ``max_message_chars``: characters of one quoted value or place in an error message,
    cut in the middle with ``...``. ``max_listed``: items listed in a note or message (gaps
    between frame numbers, ...) before "and N more".
    """

    max_bytes: int = 256 * 2**20
    max_depth: int = 100
    max_number_chars: int = 100
    max_coordinate: float = 1e6
    max_time: float = 1e10
    max_fps: float = 2000.0
    max_message_chars: int = 120
    max_listed: int = 10

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ParameterError(f"limit {f.name}: expected a positive number, got {value!r}")
            if value != value or value == float("inf"):
                raise ParameterError(f"limit {f.name}: expected a finite number, got {value!r}")


def limits_from_text(text: str, base: Limits | None = None) -> Limits:
    """``base`` (default :class:`Limits`) with the changes of ``"name=value,name=value"``
    (the form of ``ESEC_LIMITS``); unknown names and bad values are a ParameterError."""
    limits = base if base is not None else Limits()
    kinds = {f.name: f.type for f in fields(Limits)}
    changes: dict[str, Any] = {}
    for item in text.replace(";", ",").split(","):
        if not item.strip():
            continue
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in kinds:
            raise ParameterError(
                f"{ENV_VAR}: expected NAME=VALUE with NAME one of "
                f"{', '.join(kinds)}, got {item.strip()[:60]!r}"
            )
        try:
            number = float(value)
        except ValueError:
            raise ParameterError(
                f"{ENV_VAR}: {name}: expected a number, got {value.strip()[:60]!r}"
            ) from None
        if kinds[name] == "int":
            if not number.is_integer():
                raise ParameterError(f"{ENV_VAR}: {name}: expected an integer, got {value!r}")
            changes[name] = int(number)
        else:
            changes[name] = number
    return replace(limits, **changes) if changes else limits


_CURRENT: ContextVar[Limits | None] = ContextVar("esec_limits", default=None)
_FROM_ENV: dict[str, Limits] = {}


def current_limits() -> Limits:
    """The limits in force: those of the innermost :func:`using_limits`, else the defaults
    changed by ``ESEC_LIMITS``."""
    limits = _CURRENT.get()
    if limits is not None:
        return limits
    text = os.environ.get(ENV_VAR, "")
    if text not in _FROM_ENV:
        _FROM_ENV[text] = limits_from_text(text)
    return _FROM_ENV[text]


@contextmanager
def using_limits(limits: Limits | None = None, **changes: int | float) -> Iterator[Limits]:
    """Run a block with other limits: ``with using_limits(max_depth=500): ...``."""
    base = limits if limits is not None else current_limits()
    chosen = replace(base, **cast(dict[str, Any], changes)) if changes else base
    token = _CURRENT.set(chosen)
    try:
        yield chosen
    finally:
        _CURRENT.reset(token)


def raise_hint(name: str, limits: Limits) -> str:
    """``limit max_depth = 100 (raise it with ESEC_LIMITS=max_depth=N)``: how a message
    names the limit that refused a file."""
    value = getattr(limits, name)
    shown = f"{value:g}" if isinstance(value, float) else str(value)
    return f"limit {name} = {shown} (raise it with {ENV_VAR}={name}=N)"
