"""``esec tree``: the prediction tree of thesis §4.10 over the action library."""

from __future__ import annotations

import click

from esec.cli._common import LibrarySource, emit_json, json_option, library_folder_option
from esec.learn.tree import tree_from_chains

__all__ = ["register"]


@click.command("tree",
               short_help="prediction tree: at which column each library action becomes unique")
@click.option("--sec", is_flag=True,
              help="use the SECs (touch rows, own columns) instead of the ESECs")
@json_option("print the table as JSON")
@library_folder_option
def tree(sec: bool, as_json: bool, library: LibrarySource) -> int:
    """Build the prediction tree of thesis §4.10 over the library: actions with identical
    first columns stay together; print the tree and, per action, the column E at which it
    is unique and its prediction power P_E = (1 - E/N)*100."""
    result = tree_from_chains(library.chains(), sec=sec)
    if as_json:
        emit_json(result.to_dict(), indent=1, fractions=True)
    else:
        print(result.to_text())
    return 0


def register(group: click.Group) -> None:
    group.add_command(tree)
