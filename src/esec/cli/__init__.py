"""The ``esec`` command line: a thin layer of typed click commands over library functions.

Adding a command
----------------
Write a module ``esec/cli/<name>.py`` with a module docstring and a function
``register(group: click.Group) -> None`` that adds its command(s) with
``@group.command(...)``; give every command a docstring (its ``--help`` description) and a
``short_help``. Then add one row per command to :data:`COMMANDS` below: that table is the
only place where commands are registered, its order is the order of ``esec --help``, and
its one-line help is what ``esec --help`` shows (``tests/test_cli_layout.py`` checks that
it is the command's own ``short_help``). Command modules never import each other; what
they share lives in :mod:`esec.cli._common`.

Start-up
--------
A command's module is imported only when that command runs (or shows its ``--help``):
``esec --help`` imports no command module, and ``esec extract`` not the learners. Command
modules import heavy libraries (scikit-learn, SciPy, hmmlearn, matplotlib) inside the
functions that use them (``benchmarks/cli_startup.py``, ``docs/performance.md``).

Errors
------
Every :class:`~esec.errors.EsecError` and every usage error (unknown option, missing
argument, bad choice) becomes ONE line ``esec: error: ...`` on stderr and exit status 2;
no traceback and no usage block reach the user. Warnings are lines ``esec: warning: ...``
on stderr. Commands check their outputs before they work (``esec.cli._common.output_file``
and ``output_folder``); an :class:`OSError` that still escapes a command (a disk that
fills, standard output on a full device) is the last resort's one line, also status 2.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import click

from esec import __version__
from esec.errors import EsecError, SkippedFileWarning, one_line

__all__ = ["COMMANDS", "COMMAND_MODULES", "build_cli", "main"]

#: Every command: its name, the module that registers it and its one-line help, in the
#: order shown by ``esec --help``.
COMMANDS: tuple[tuple[str, str, str], ...] = (
    ("extract", "esec.cli.extract", "print the ESEC (or SEC) of a recording"),
    ("explain", "esec.cli.extract", "tell a recording's chain in words, column by column"),
    ("simulate", "esec.cli.simulate", "write simulated recordings of the ten VR cube actions"),
    ("validate", "esec.cli.validate", "check recordings against the esec.recording/1 format"),
    ("library", "esec.cli.library", "the theoretical library of 35 ideal action chains"),
    ("tree", "esec.cli.tree",
     "prediction tree: at which column each library action becomes unique"),
    ("cluster", "esec.cli.cluster",
     "cluster the library actions by chain similarity (complete linkage)"),
    ("grammar", "esec.cli.grammar",
     "transition grammar (CFG/PCFG) learned from the library, beside Table 3"),
    ("theory", "esec.cli.theory",
     "write docs/theory.md: library analyses beside the thesis' numbers"),
    ("classify", "esec.cli.recognise", "classify recordings by their nearest chain"),
    ("predict", "esec.cli.recognise", "predict recordings' actions online, as early as possible"),
    ("evaluate", "esec.cli.recognise", "cross-validate recognition and prediction on a data set"),
    ("noise", "esec.cli.noise", "detection and correction rates of denoising (clean data known)"),
    ("convert", "esec.cli.convert",
     "convert real tracker output (KIT bimanual, MANIAC) to recordings"),
    ("episodes", "esec.cli.episodes",
     "per-hand episodes of a long take, each classified and predicted"),
    ("view", "esec.cli.view", "replay a recording with its ESEC in the browser"),
    ("study", "esec.cli.study", "the human prediction study: serve, export, import, analyse"),
    ("demo", "esec.cli.demo", "simulate a small data set, evaluate ESEC/SEC/HMM, write a report"),
    ("experiment", "esec.cli.demo", "the full simulated evaluation behind docs/experiments"),
)

#: Modules that register sub-commands, in the order of their first command in ``esec --help``.
COMMAND_MODULES: tuple[str, ...] = tuple(dict.fromkeys(module for _, module, _ in COMMANDS))

_CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


class _Group(click.Group):
    """The ``esec`` group: commands in registration order, not alphabetical; a command
    listed in ``lazy`` (name -> (module, one-line help)) is registered by importing its
    module the first time it is looked up."""

    def __init__(self, *args: Any, lazy: Mapping[str, tuple[str, str]] | None = None,
                 **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.lazy: dict[str, tuple[str, str]] = dict(lazy or {})

    def list_commands(self, ctx: click.Context) -> list[str]:
        return [*self.lazy, *(name for name in self.commands if name not in self.lazy)]

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands and cmd_name in self.lazy:
            importlib.import_module(self.lazy[cmd_name][0]).register(self)
        return self.commands.get(cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """As click's, but a command not loaded yet shows its one-line help from the table
        (``esec --help`` imports no command module)."""
        names = self.list_commands(ctx)
        rows = []
        for name in names:
            cmd = self.commands.get(name)
            if cmd is None and name not in self.lazy:
                continue
            if cmd is not None and cmd.hidden:
                continue
            rows.append((name, cmd))
        if not rows:
            return
        limit = formatter.width - 6 - max(len(name) for name, _ in rows)
        with formatter.section("Commands"):
            formatter.write_dl([
                (name, self.lazy[name][1] if cmd is None else cmd.get_short_help_str(limit))
                for name, cmd in rows
            ])


def build_cli(modules: Sequence[str] | None = None, *, lazy: bool = True) -> click.Group:
    """The ``esec`` group with the commands of ``modules`` (default
    :data:`COMMAND_MODULES`). ``lazy`` (default) imports a command's module when the
    command is first looked up; ``lazy=False`` registers every command at once."""
    chosen = COMMAND_MODULES if modules is None else tuple(modules)
    table = {name: (module, short) for name, module, short in COMMANDS if module in chosen}

    @click.group(cls=_Group, context_settings=_CONTEXT, lazy=table if lazy else None)
    @click.version_option(__version__, "--version", prog_name="esec",
                          message="%(prog)s %(version)s")
    def esec() -> None:
        """Enriched Semantic Event Chains: recognise and predict manipulation actions from
        how tracked objects relate in space and time."""

    if not lazy:
        for name in chosen:
            importlib.import_module(name).register(esec)
    else:  # a module of ``modules`` with no row in the table: registered at once
        for name in chosen:
            if name not in {module for module, _ in table.values()}:
                importlib.import_module(name).register(esec)
    assert isinstance(esec, click.Group)
    return esec


def _one_line(text: str) -> str:
    return " ".join(part.strip() for part in text.splitlines() if part.strip())


def _show_warning(message: Warning | str, category: type[Warning], filename: str,
                  lineno: int, file: Any = None, line: str | None = None) -> None:
    """The library's :class:`~esec.errors.SkippedFileWarning` as one ``esec: warning:``
    line, like every other warning of the CLI."""
    print(f"esec: warning: {one_line(str(message))}", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``esec`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    with warnings.catch_warnings():
        # A data set read twice (checked, then extracted) names its skipped files once.
        warnings.filterwarnings("once", category=SkippedFileWarning)
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    cli = build_cli()
    plain = sys.stdout
    stdout: Any = _Stdout(plain)
    sys.stdout = stdout
    try:
        return _run(cli, args, stdout)
    finally:
        if sys.stdout is stdout:
            sys.stdout = plain


def _run(cli: click.Group, args: list[str], stdout: Any) -> int:
    try:
        if not args:
            raise click.UsageError("expected a command; see 'esec --help'")
        code = cli.main(args=args, prog_name="esec", standalone_mode=False)
        sys.stdout.flush()  # a full device fails here, not at the interpreter's exit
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
    except OSError as exc:  # the last resort: a write no command check could foresee
        print(f"esec: error: {_os_error_line(exc)}", file=sys.stderr)
        return 2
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


class _StdoutError(OSError):
    """An :class:`OSError` of writing to standard output (a full device, a closed file)."""


class _Stdout:
    """``sys.stdout`` while a command runs: the stream itself, except that an
    :class:`OSError` of a write or flush (a closed pipe aside) becomes a
    :class:`_StdoutError`, so that the error line can say it was standard output."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        return int(self._guarded(self._stream.write, text))

    def flush(self) -> None:
        self._guarded(self._stream.flush)

    @staticmethod
    def _guarded(call: Any, *args: Any) -> Any:
        try:
            return call(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise _StdoutError(exc.errno, exc.strerror) from None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _os_error_line(exc: OSError) -> str:
    """The one line for an :class:`OSError` of a command: standard output, or the file it
    names (the target of a rename, not esec's temporary file beside it)."""
    reason = exc.strerror or str(exc)
    if isinstance(exc, _StdoutError):
        _reader_gone()  # what stays buffered goes to the null device at exit
        return f"cannot write to standard output: {reason}"
    name = exc.filename2 if exc.filename2 is not None else exc.filename
    if name is None:
        return reason
    path = Path(os.fsdecode(name))
    temporary = re.fullmatch(r"\.(.+)\.[^.]+\.tmp", path.name)  # esec.fileio's
    if temporary:
        path = path.with_name(temporary[1])
    return f"{path}: cannot write: {reason}" if temporary else f"{path}: {reason}"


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
