"""The shape of the command line: one registration list, no command module importing
another, a description for every command, ``--version``, one-line usage errors."""

from __future__ import annotations

import ast
import importlib
import io
import subprocess
import sys
from pathlib import Path

import click
import pytest

import esec
from esec.cli import COMMAND_MODULES, COMMANDS, build_cli, main

CLI = Path(esec.__file__).parent / "cli"


def test_every_command_module_is_registered_and_imports_no_other() -> None:
    modules = {p.stem for p in CLI.glob("*.py") if not p.stem.startswith("_")}
    assert {m.rsplit(".", 1)[1] for m in COMMAND_MODULES} == modules
    for path in CLI.glob("*.py"):
        if path.stem == "__init__":
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = ([node.module or ""] if isinstance(node, ast.ImportFrom)
                     else [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            for name in names:
                if name.startswith("esec.cli"):
                    assert name == "esec.cli._common", f"{path.name} imports {name}"


def _commands(group: click.Group, prefix: str = "esec") -> list[tuple[str, click.Command]]:
    out = []
    for name, cmd in group.commands.items():
        out.append((f"{prefix} {name}", cmd))
        if isinstance(cmd, click.Group):
            out.extend(_commands(cmd, f"{prefix} {name}"))
    return out


def test_every_command_has_a_description() -> None:
    commands = _commands(build_cli(lazy=False))
    assert len(commands) >= 17
    for path, cmd in commands:
        assert cmd.help and len(cmd.help.split()) >= 6, path
        assert cmd.short_help, path
        for p in cmd.params:
            if isinstance(p, click.Option) and p.name != "help":
                assert p.help, f"{path} {p.opts[0]} has no help"


def test_register_adds_to_the_group() -> None:
    group = build_cli(["esec.cli.tree"], lazy=False)
    assert list(group.commands) == ["tree"]
    importlib.import_module("esec.cli.grammar").register(group)
    assert list(group.commands) == ["tree", "grammar"]


def test_the_command_table_is_what_the_modules_register() -> None:
    # The lazy group shows COMMANDS' one-line help without importing the modules: it must
    # be every command's own short help, in the modules' registration order.
    eager = build_cli(lazy=False)
    assert [name for name, _, _ in COMMANDS] == list(eager.commands)
    for name, module, short in COMMANDS:
        cmd = eager.commands[name]
        assert cmd.callback is not None and (
            cmd.callback.__module__ == module or isinstance(cmd, click.Group)), name
        assert cmd.short_help == short, name
    lazy = build_cli()
    ctx = click.Context(lazy, info_name="esec")
    assert lazy.list_commands(ctx) == list(eager.commands)
    assert lazy.get_help(ctx) == eager.get_help(click.Context(eager, info_name="esec"))


def test_a_lazy_command_loads_its_module_on_first_use() -> None:
    lazy = build_cli()
    assert lazy.commands == {}
    ctx = click.Context(lazy, info_name="esec")
    cmd = lazy.get_command(ctx, "predict")
    assert cmd is not None and cmd.name == "predict"
    # The module registers all of its commands at once, and nothing else.
    assert set(lazy.commands) == {"classify", "predict", "evaluate"}
    assert lazy.get_command(ctx, "frobnicate") is None


def test_start_up_imports_no_command_module_and_no_heavy_library() -> None:
    # A fresh interpreter, as every `esec` command starts: `esec --help` imports no command
    # module and no numpy; `esec extract --help` and every other command module (imported
    # as --help needs it) no scikit-learn, SciPy, hmmlearn or matplotlib.
    code = (
        "import io, sys, contextlib\n"
        "from esec.cli import main, build_cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['--help']) == 0\n"
        "print(sorted(m for m in sys.modules if m.startswith('esec.cli.') or m == 'numpy'))\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['extract', '--help']) == 0\n"
        "print('numpy' in sys.modules)\n"
        "build_cli(lazy=False)\n"
        "heavy = ('sklearn', 'scipy', 'hmmlearn', 'matplotlib')\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & set(heavy)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out == ["[]", "False", "[]"]


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"esec {esec.__version__}\n"


@pytest.mark.parametrize(("argv", "needle"), [
    (["frobnicate"], "frobnicate"),
    (["tree", "--bogus"], "--bogus"),
    (["simulate"], "--out"),
    (["cluster", "--cut", "abc"], "--cut"),
    ([], "expected a command"),
])
def test_usage_errors_are_one_line(capsys: pytest.CaptureFixture[str], argv: list[str],
                                   needle: str) -> None:
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "error:" in err and needle in err
    assert "Usage:" not in err and "Traceback" not in err


def test_help_exits_zero(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["classify", "--help"]) == 0
    out = capsys.readouterr().out
    assert "Classify each recording" in out and "--library-dir" in out


@pytest.mark.parametrize(("argv", "needle"), [
    (["evaluate", "somewhere", "--library"], "--library applies only with --from"),
    (["evaluate", "somewhere", "--ground-truth", "gt"], "--ground-truth applies only"),
    (["cluster", "--online", "--cut", "0.3"], "--cut applies only without --online"),
    (["cluster", "--threshold", "50"], "--threshold applies only with --online"),
    (["classify", "r.json", "--library", "--units", "mm"], "--units applies only with --from"),
    (["predict", "r.json", "--library", "--hand", "left"], "--hand applies only with --from"),
    (["evaluate", "t", "--from", "kit-bimanual", "--cv", "3"], "--cv applies only"),
])
def test_an_option_that_does_not_apply_is_an_error(
        capsys: pytest.CaptureFixture[str], argv: list[str], needle: str) -> None:
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and needle in err


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_draws_on_a_terminal_only(monkeypatch: pytest.MonkeyPatch) -> None:
    from esec.cli._common import terminal_progress
    from esec.fileio import Progress

    pipe = io.StringIO()
    monkeypatch.setattr(sys, "stderr", pipe)
    with terminal_progress() as cb:
        assert cb is None
        bar = Progress(3, "reading")
        for _ in range(3):
            bar.advance()
    assert pipe.getvalue() == ""
    tty = _Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    with terminal_progress() as cb:
        assert cb is not None
        bar = Progress(3, "reading")  # library code given no callback reports to the CLI's
        for _ in range(3):
            bar.advance()
    shown = tty.getvalue()
    assert "reading" in shown and "3/3" in shown and "elapsed" in shown and "left" in shown
