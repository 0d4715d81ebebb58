"""``esec view RECORDING [--train DIR] [--out page.html | --serve]``: replay a recording in
3-D beside its ESEC, which grows column by column in sync (and, with ``--train``, ESEC's
class belief over time and its decision moment)."""

from __future__ import annotations

from pathlib import Path

import click

from esec.cli._common import (
    Tuning,
    output_file,
    read_checked,
    strict_option,
    terminal_progress,
    tuning_options,
)
from esec.errors import ParameterError

__all__ = ["register"]


@click.command("view", short_help="replay a recording with its ESEC in the browser")
@click.argument("recording", metavar="RECORDING")
@click.option("--train", metavar="DIR", default=None,
              help="labelled data set: add ESEC's class belief over time and its decision")
@click.option("--out", metavar="FILE", default=None,
              help="write one self-contained HTML file (default: RECORDING's name + .html "
                   "in the current folder); its folder must exist")
@click.option("--serve", is_flag=True, help="serve the page instead of writing it")
@click.option("--host", default="127.0.0.1", show_default=True, help="with --serve")
@click.option("--port", type=int, default=8000, show_default=True,
              help="with --serve; 0 picks a free port")
@strict_option
@tuning_options()
def view(recording: str, train: str | None, out: str | None, serve: bool, host: str,
         port: int, strict: bool, tuning: Tuning) -> int:
    """Write (or serve) a page that replays RECORDING in 3-D with play, pause, scrub and
    speed: objects in their recorded colours, the hand and the ground marked, and the ESEC
    matrix below growing column by column, the current column highlighted. The page works
    offline: three.js is inside it."""
    from esec.viz.serve import check_port, page_app, run_app
    from esec.viz.view import view_page

    if serve and out is not None:
        raise ParameterError("--out and --serve: expected one of them, not both")
    if serve:
        check_port(port)
    target = None if serve else output_file(
        out if out is not None else Path(recording).name.split(".")[0] + ".html", "--out")
    params = tuning.params()
    rec = read_checked(recording, strict, params)
    with terminal_progress():
        html = view_page(rec, train, params)
    if serve:
        run_app(page_app(html), host, port, announce=lambda line: click.echo(line, err=True))
        return 0
    assert target is not None
    from esec.fileio import atomic_write_text

    try:
        atomic_write_text(target, html)
    except OSError as exc:
        raise ParameterError(f"--out {target}: cannot write: {exc.strerror}") from None
    click.echo(f"wrote {target}")
    return 0


def register(group: click.Group) -> None:
    group.add_command(view)
