"""``esec library``: list, show and check the ideal chains of the theoretical library."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from esec.cli._common import (
    LibrarySource,
    emit_json,
    json_option,
    library_folder_option,
    print_table,
)
from esec.errors import ChainError
from esec.library import LibraryAction, action, action_to_text, read_action, read_library

__all__ = ["action_to_json", "register"]


def action_to_json(act: LibraryAction) -> dict[str, Any]:
    """``Chain.to_dict()`` of the action plus its library metadata (extra keys only)."""
    doc = act.chain.to_dict()
    doc.update(
        {
            "number": act.number,
            "title": act.title,
            "group": act.group,
            "subgroup": act.subgroup,
            "source": act.source,
            "events": list(act.events),
        }
    )
    return doc


@click.group("library", short_help="the theoretical library of 35 ideal action chains")
def library_group() -> None:
    """List, show or check the ideal ESECs of the thesis' 35 actions (or of a folder of
    your own .esec files)."""


@library_group.command("list", short_help="list the actions (number, name, group, columns)")
@json_option("print a JSON list of the names")
@library_folder_option
def list_actions(as_json: bool, library: LibrarySource) -> int:
    """List the library's actions: number, name, group/subgroup, columns and title."""
    lib = library.actions()
    if as_json:
        emit_json(list(lib))
        return 0
    print_table(("no", "name", "group/subgroup", "cols", "title"),
                [(a.number, a.name, f"{a.group}/{a.subgroup}", a.chain.n_columns, a.title)
                 for a in lib.values()])
    return 0


@library_group.command("show", short_help="print one action's chain and event sentences")
@click.argument("name", metavar="NAME")
@json_option("print the esec.chain/1 JSON (as 'esec extract') plus metadata")
@click.option("--esec", "as_file", is_flag=True,
              help="print the action's .esec file (format esec.library/1: a template for "
                   "your own --library-dir actions)")
@library_folder_option
def show(name: str, as_json: bool, as_file: bool, library: LibrarySource) -> int:
    """Print one action's ideal chain (see 'esec library list' for the names) and the
    thesis' sentence for each of its events."""
    if as_json and as_file:
        raise click.UsageError("give --json or --esec, not both")
    if library.folder is not None:
        lib = library.actions()
        if name not in lib:
            raise ChainError(
                f"{library.folder}: unknown library action {name!r}; expected one of "
                f"{', '.join(lib)}"
            )
        act = lib[name]
    else:
        act = action(name)
    if as_json:
        emit_json(action_to_json(act), indent=1)
        return 0
    if as_file:
        print(action_to_text(act), end="")
        return 0
    print(
        f"{act.number}. {act.title} ({act.name}) — {act.group}/{act.subgroup}, "
        f"{act.chain.n_columns} columns"
    )
    print(f"source: {act.source}")
    print()
    print(act.chain.to_table())
    print()
    for k, sentence in enumerate(act.events, start=1):
        print(f"{k:>3}) {sentence}")
    return 0


@library_group.command("check", short_help="parse and validate user library files or folders")
@click.argument("paths", nargs=-1, required=True, metavar="PATH...")
def check(paths: tuple[str, ...]) -> int:
    """Parse and validate .esec files, or every .esec file of a folder."""
    count = 0
    for path in paths:
        p = Path(path)
        if p.is_dir():
            count += len(read_library(p))
        elif p.exists():
            read_action(p)
            count += 1
        else:
            raise ChainError(f"{p}: no such file or folder")
    print(f"ok: {count} library action{'s' if count != 1 else ''} valid")
    return 0


def register(group: click.Group) -> None:
    group.add_command(library_group)
