"""The ``esec`` command line: a thin layer of typed click commands over library functions.

Adding a command
----------------
Write a module ``esec/cli/<name>.py`` with a module docstring and a function
``register(group: click.Group) -> None`` that adds its command(s) with
``@group.command(...)``; give every command a docstring (its ``--help`` description).
Then add the module's name to :data:`COMMAND_MODULES` below: that tuple is the only place
where commands are registered, and its order is the order of ``esec --help``. Command
modules never import each other; what they share lives in :mod:`esec.cli._common`.

Errors
------
Every :class:`~esec.errors.EsecError` and every usage error (unknown option, missing
argument, bad choice) becomes ONE line ``esec: error: ...`` on stderr and exit status 2;
no traceback and no usage block reach the user. Warnings are lines ``esec: warning: ...``
on stderr.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence

import click

from esec import __version__
from esec.errors import EsecError

__all__ = ["COMMAND_MODULES", "build_cli", "main"]

#: Modules that register sub-commands, in the order shown by ``esec --help``.
COMMAND_MODULES: tuple[str, ...] = (
    "esec.cli.extract",
    "esec.cli.simulate",
    "esec.cli.validate",
    "esec.cli.library",
    "esec.cli.tree", "esec.cli.cluster", "esec.cli.grammar", "esec.cli.theory",
    "esec.cli.recognise",
    "esec.cli.noise",
    "esec.cli.convert", "esec.cli.episodes",
    "esec.cli.view", "esec.cli.study",
    "esec.cli.demo",
)

_CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


class _Group(click.Group):
    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(self.commands)  # registration order, not alphabetical


def build_cli(modules: Sequence[str] | None = None) -> click.Group:
    """The ``esec`` group with the commands of ``modules`` (default
    :data:`COMMAND_MODULES`)."""

    @click.group(cls=_Group, context_settings=_CONTEXT)
    @click.version_option(__version__, "--version", prog_name="esec",
                          message="%(prog)s %(version)s")
    def esec() -> None:
        """Enriched Semantic Event Chains: recognise and predict manipulation actions from
        how tracked objects relate in space and time."""

    for name in COMMAND_MODULES if modules is None else modules:
        importlib.import_module(name).register(esec)
    return esec


def _one_line(text: str) -> str:
    return " ".join(part.strip() for part in text.splitlines() if part.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``esec`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    cli = build_cli()
    stdout = sys.stdout
    try:
        if not args:
            raise click.UsageError("expected a command; see 'esec --help'")
        code = cli.main(args=args, prog_name="esec", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code)
    except click.UsageError as exc:
        where = exc.ctx.command_path if exc.ctx is not None else "esec"
        print(f"{where}: error: {_one_line(exc.format_message())}", file=sys.stderr)
        return 2
    except click.ClickException as exc:
        print(f"esec: error: {_one_line(exc.format_message())}", file=sys.stderr)
        return 2
    except EsecError as exc:
        print(f"esec: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return _reader_gone()
    except SystemExit:
        # click answers a closed pipe by wrapping sys.stdout and exiting 1; the command did
        # its work and the reader (``esec ... | head``) stopped reading: exit 0, as above.
        if sys.stdout is not stdout:
            return _reader_gone()
        raise
    except (KeyboardInterrupt, click.Abort):
        print("esec: interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


def _reader_gone() -> int:
    """Exit status 0 for a reader that closed the pipe, with stdout pointed at the null
    device so that the interpreter's last flush fails neither (it would exit 120)."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.__stdout__.fileno() if sys.__stdout__ is not None else 1)
        os.close(null)
    except (OSError, ValueError):
        pass
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
