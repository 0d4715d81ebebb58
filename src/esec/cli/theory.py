"""``esec theory``: write ``docs/theory.md``, every analysis of the ideal library beside
the thesis' numbers."""

from __future__ import annotations

import sys

import click

from esec.cli._common import LibrarySource, library_folder_option, output_file
from esec.fileio import all_or_nothing
from esec.report.theory import theory_markdown, write_theory

__all__ = ["register"]


@click.command("theory",
               short_help="write docs/theory.md: library analyses beside the thesis' numbers")
@click.option("--out", metavar="FILE.md", default="docs/theory.md",
              help="where to write (default docs/theory.md; '-' for stdout); its folder must "
              "exist, and gets dendrogram.png too")
@library_folder_option
def theory(out: str, library: LibrarySource) -> int:
    """Recompute the thesis' analyses of its 35 ideal chains (prediction tree, clustering,
    grammar) from the library and write them beside the printed figures as Markdown."""
    if out != "-":
        output_file(out, "--out")
    actions = list(library.actions().values())
    source = library.describe()
    if out == "-":
        sys.stdout.write(theory_markdown(actions, source))
        return 0
    with all_or_nothing():  # the page and its figure, or neither
        write_theory(out, actions, source)
    print(f"wrote {out}")
    return 0


def register(group: click.Group) -> None:
    group.add_command(theory)
