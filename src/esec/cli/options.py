"""Options shared by the commands that extract chains: the parameter profile, single
parameter overrides and the temporal filter, all ending in one frozen :class:`Params`."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import fields

from esec.errors import ParameterError
from esec.params import PROFILES, Params

__all__ = ["add_param_options", "params_from_args", "terminal_progress"]


def add_param_options(
    p: argparse.ArgumentParser, min_hold: bool = True, profile: str = "thesis"
) -> None:
    p.add_argument("--profile", default=profile, metavar="NAME",
                   help=f"parameter profile: {', '.join(PROFILES)} (default {profile})")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="override one threshold of the profile, e.g. contact_tolerance=0.01 "
                   "(repeatable)")
    if min_hold:
        p.add_argument("--min-hold", type=int, default=None, metavar="N",
                       help="temporal filter: accept a relation change once it held N frames")


def params_from_args(args: argparse.Namespace) -> Params:
    """The profile, then ``--min-hold``, then every ``--param`` (unknown names and bad
    values are errors naming the option)."""
    name = getattr(args, "profile", "thesis")
    if name not in PROFILES:
        raise ParameterError(f"--profile: expected one of {', '.join(PROFILES)}, got {name!r}")
    params = PROFILES[name]
    hold = getattr(args, "min_hold", None)
    if hold is not None:
        if hold < 1:
            raise ParameterError(f"--min-hold: expected an integer >= 1, got {hold}")
        params = params.with_(min_hold_frames=hold)
    types = {f.name: f.type for f in fields(Params)}
    changes: dict[str, object] = {}
    for item in getattr(args, "param", []) or []:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"--param: expected NAME=VALUE, got {item!r}")
        if key not in types:
            raise ParameterError(
                f"--param: unknown parameter {key!r}; expected one of {', '.join(sorted(types))}"
            )
        kind = str(types[key])
        try:
            value: object = (int(text) if kind == "int" else float(text) if kind == "float"
                             else text)
        except ValueError:
            raise ParameterError(f"--param {key}: expected a {kind}, got {text!r}") from None
        changes[key] = value
    return params.with_(**changes) if changes else params


def terminal_progress(label: str) -> Callable[[int, int], None]:
    """A progress callback ``(done, total)`` for library functions: a counter on a
    terminal, silent in pipes; it clears itself when ``done`` reaches ``total``."""
    from esec.fileio import Progress

    bar: list[Progress] = []

    def step(done: int, total: int) -> None:
        if not bar:
            bar.append(Progress(total, label))
        bar[0].advance(done - bar[0].done)
        if done >= total:
            bar[0].close()

    return step
