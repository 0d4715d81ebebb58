"""What the command modules share: option groups, reading inputs, output and progress.

Command modules import from here and never from each other. Option groups are decorators
that add a few click options and hand the command one typed value instead of loose
keyword arguments (``tuning: Tuning``, ``source: Source``, ``library: LibrarySource``).
Terminal niceties (rich progress and tables) are used only when the stream is a terminal,
so output in pipes stays plain and machine-readable.
"""

from __future__ import annotations

import contextlib
import functools
import json
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Final, TypeVar

import click

from esec.errors import (
    DatasetError,
    EsecError,
    ParameterError,
    RecordingError,
    one_line,
    shorten,
)
from esec.fileio import ProgressCallback, progress_to
from esec.params import DEFAULT_PROFILE, PROFILES, Params, changed_parameters
from esec.units import PERCENT_KEYS, as_fractions, tidy_floats

__all__ = [
    "PERCENT_KEYS",
    "LibrarySource",
    "Source",
    "Tuning",
    "alignment_option",
    "as_fractions",
    "chain_model",
    "check_dataset",
    "each_file",
    "emit_json",
    "fail_unless_applies",
    "force_option",
    "given",
    "json_option",
    "library_folder_option",
    "output_file",
    "output_folder",
    "params_setup",
    "plot_path",
    "print_table",
    "read_checked",
    "refuse_existing",
    "refuse_reader_options",
    "report_findings",
    "rule_options",
    "source_options",
    "split_list",
    "strict_option",
    "take_folders",
    "terminal_progress",
    "training_samples",
    "tuning_options",
    "warn",
    "with_errors",
    "workers_option",
]

F = TypeVar("F", bound=Callable[..., Any])
T = TypeVar("T")


# ---------------------------------------------------------------- messages and output


def warn(message: str) -> None:
    """One warning line on stderr (never on stdout, which may be piped JSON)."""
    print(f"esec: warning: {one_line(message)}", file=sys.stderr, flush=True)


def report_repairs(takes: Sequence[Any]) -> None:
    """What the real-data reader repaired in ``takes`` (``Take.notes``: misread class
    names, identity switches undone, frames dropped, units), as note lines on stderr: per
    take for one, the same repair counted over several (the numbers in it as N)."""
    if len(takes) == 1:
        for n in takes[0].notes:
            print(f"esec: note: {takes[0].source}: {one_line(n)}", file=sys.stderr)
        return
    from esec.readers.take import repairs_over_takes

    for key, k in sorted(repairs_over_takes(takes).items()):
        print(f"esec: note: {one_line(key)} ({k} of {len(takes)} takes)", file=sys.stderr)


def each_file(paths: Sequence[str], work: Callable[[str], T],
              failed: dict[int, str]) -> Iterator[tuple[str, T]]:
    """``(path, work(path))`` for every path whose work succeeds. A path whose work raises
    an :class:`~esec.errors.EsecError` (a malformed file, no such file) is printed as its
    one error line and its message stored in ``failed`` under its position; the other
    paths go on, as in ``esec validate`` (the command then exits with status 2)."""
    for i, path in enumerate(paths):
        try:
            result = work(path)
        except EsecError as exc:
            print(f"esec: error: {exc}", file=sys.stderr, flush=True)
            failed[i] = str(exc)
            continue
        yield path, result


def with_errors(docs: Sequence[dict[str, Any]], failed: Mapping[int, str],
                paths: Sequence[str]) -> list[dict[str, Any]]:
    """The per-file JSON objects of :func:`each_file`'s successes in argument order, a file
    that failed standing at its place as ``{"file": ..., "error": ...}``."""
    done = iter(docs)
    return [{"file": p, "error": failed[i]} if i in failed else next(done)
            for i, p in enumerate(paths)]


def deprecated(old: str, new: str) -> None:
    warn(f"{old} is deprecated; use {new}")


def emit_json(doc: object, indent: int | None = None, *, fractions: bool = False) -> None:
    """Print one JSON document on stdout; with ``fractions`` the library's percentages
    turned into fractions (:func:`as_fractions`)."""
    doc = as_fractions(doc) if fractions else doc
    print(json.dumps(tidy_floats(doc), indent=indent), flush=True)


def is_terminal(stream: Any) -> bool:
    return bool(getattr(stream, "isatty", lambda: False)())


def print_table(header: Sequence[str], rows: Sequence[Sequence[object]],
                title: str | None = None) -> None:
    """A table on stdout: rich on a terminal, plain aligned columns in a pipe (so that
    scripts can split lines on whitespace)."""
    if is_terminal(sys.stdout):
        from rich.console import Console
        from rich.table import Table

        table = Table(*header, title=title, title_justify="left")
        for row in rows:
            table.add_row(*(str(c) for c in row))
        Console().print(table)
        return
    cells = [list(header), *[[str(c) for c in row] for row in rows]]
    widths = [max(len(r[k]) for r in cells) for k in range(len(header))]
    if title:
        print(title)
    for r in cells:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())


def split_list(text: str, what: str, choices: Sequence[str] | None = None) -> list[str]:
    """The items of a comma-separated option; with ``choices``, an unknown item is the
    option's error (before any work is done), naming the option and the choices."""
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise ParameterError(f"{what}: expected a comma-separated list, got {text!r}")
    if choices is not None:
        for item in items:
            if item not in choices:
                raise ParameterError(
                    f"{what}: expected one of {', '.join(choices)}, got {item!r}")
    return items


def plot_path(path: str, option: str = "--plot") -> str:
    """``path`` if its extension names a figure format we write (png, pdf, svg); else
    the one-line error, before any work is done."""
    from esec.report.figures import figure_format

    figure_format(path, option)
    return path


# ---------------------------------------------------------------- output paths
#
# The rule for every command that writes: an output is checked before any work is done
# (``output_file`` / ``output_folder``), so that a wrong path is one error line at once, not
# a traceback after a long run. An output FILE's folder must exist (esec makes no folders
# for a file: a typo in a folder name is an error, not a new folder). An output FOLDER
# (``--out DIR``) is made when missing, but the folder above it must exist. Commands whose
# output is several files write them all or none (:func:`esec.fileio.all_or_nothing`).


def _holder_error(path: str, option: str, folder: Path, missing: str) -> ParameterError | None:
    """Why ``folder`` cannot hold the output ``path`` (None when it can): it, or a folder
    above it, is a file, or it is missing (``missing`` says what to do), or nothing can be
    written in it."""
    if not folder.is_dir():
        for p in (*reversed(folder.parents), folder):
            if p.exists() and not p.is_dir():
                return ParameterError(f"{option} {path}: {p} is a file, not a folder")
        return ParameterError(f"{option} {path}: no such folder {folder} ({missing})")
    import os
    import tempfile

    try:
        fd, probe = tempfile.mkstemp(prefix=".esec-", suffix=".probe", dir=folder)
    except OSError as exc:
        return ParameterError(f"{option} {path}: cannot write in {folder}: "
                              f"{exc.strerror or exc}")
    os.close(fd)
    Path(probe).unlink(missing_ok=True)
    return None


def output_file(path: str, option: str) -> Path:
    """``path`` checked as an output file before any work: not a folder, in a folder that
    exists and can be written in; else the one-line error naming ``option``. An existing
    file is replaced (atomically) when the command is done."""
    target = Path(path)
    if target.is_dir():
        raise ParameterError(f"{option} {path}: is a folder; expected a file name")
    error = _holder_error(path, option, target.parent,
                          "esec makes no folders for an output file: make it first, or fix "
                          "the name")
    if error is not None:
        raise error
    return target


def output_folder(path: str, option: str) -> Path:
    """``path`` checked as an output folder before any work: a folder that can be written
    in, or a missing one in a folder that exists (it is made when the command writes);
    else the one-line error naming ``option``."""
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ParameterError(f"{option} {path}: is a file; expected a folder")
    error = _holder_error(path, option, target if target.is_dir() else target.parent,
                          "esec makes the output folder, not the folders above it: make "
                          "them first, or fix the name")
    if error is not None:
        raise error
    return target


def force_option(what: str) -> Callable[[F], F]:
    """``--force``: write into an output folder although ``what``."""
    return click.option("--force", is_flag=True,
                        help=f"write into --out although {what} (files of the same name are "
                        "replaced)")


def refuse_existing(folder: Path, paths: Sequence[Path], force: bool,
                    option: str = "--out") -> None:
    """The error for writing ``paths`` into ``folder`` when some of them exist already
    (they would be replaced without a word), unless ``force``."""
    if force:
        return
    there = [p for p in paths if p.exists()]
    if there:
        more = f" and {len(there) - 1} more" if len(there) > 1 else ""
        raise ParameterError(
            f"{option} {folder}: would replace {there[0]}{more} already there; give a new "
            "folder, or --force to replace them")


def given(name: str) -> bool:
    """Whether the user gave option ``name`` (its parameter name) on the command line,
    as opposed to its default."""
    from click.core import ParameterSource

    ctx = click.get_current_context(silent=True)
    return ctx is not None and ctx.get_parameter_source(name) is ParameterSource.COMMANDLINE


def source_given(source: Source, include_hand: bool = False) -> list[str]:
    """The reader options given on the command line (for refusing them without --from)."""
    names = [("fps", "--fps"), ("units", "--units"), ("up", "--up"), ("classes", "--classes"),
             ("exclude_other_hand", "--exclude-other-hand")]
    if include_hand:
        names.append(("hand", "--hand"))
    return [opt for name, opt in names if given(name)]


def refuse_reader_options(source: Source, include_hand: bool = True) -> None:
    """Reader options without ``--from`` are an error (they would be ignored)."""
    if source.fmt is None:
        opts = source_given(source, include_hand)
        if opts:
            raise ParameterError(f"{opts[0]} applies only with --from (a take folder)")


def fail_unless_applies(given: bool, option: str, applies: bool, when: str) -> None:
    """An option the user gave that this invocation does not use is an error, not
    silently ignored."""
    if given and not applies:
        raise ParameterError(f"{option} applies only {when}")


# ---------------------------------------------------------------- reading recordings


def strict_option(f: F) -> F:
    return click.option("--strict", is_flag=True,
                        help="treat plausibility warnings (units, up axis, fps, field-name "
                        "typos) as errors: exit status 2")(f)


def report_findings(findings: Sequence[Any], strict: bool) -> None:
    """Show plausibility findings, each once, as warnings; with ``strict`` the first one
    (and how many more) becomes the error."""
    if not findings:
        return
    if strict:
        more = len(findings) - 1
        extra = f" (and {more} more warning{'s' if more > 1 else ''})" if more else ""
        first = findings[0]
        raise RecordingError(first.source, first.path, f"{first.message}{extra} [--strict]")
    for w in findings:
        warn(str(w))


def read_checked(path: str, strict: bool = False, params: Params | None = None) -> Any:
    """Read a recording and show its plausibility warnings once (errors with
    ``strict``); ``params``: the ones the chain will use (its contact tolerance)."""
    from esec.recording.plausibility import CONTACT_TOLERANCE, read_recording_checked

    rec, findings = read_recording_checked(
        path, CONTACT_TOLERANCE if params is None else params.contact_tolerance)
    report_findings(findings, strict)
    return rec


def check_dataset(folder: str | None, strict: bool = False, limit: int = 5) -> None:
    """Check every recording of a data set folder and show the warnings of the first
    ``limit`` files that have any, then how many more files do (or, with ``strict``,
    fail on the first)."""
    if not folder:
        return
    from esec.recording import dataset_files
    from esec.recording.plausibility import read_recording_checked

    try:
        files = dataset_files(folder)
    except EsecError:
        return  # the command's own reading reports a bad folder
    if strict and files.skipped:
        raise DatasetError(files.skipped_note(folder) + "; --strict refuses them")
    paths = list(files.recordings)
    bad = 0
    relabelled: list[str] = []
    from esec.fileio import progress

    for path in progress(paths, len(paths), f"checking {Path(folder).name or folder}"):
        try:
            rec, findings = read_recording_checked(path)
        except EsecError:
            return  # the command's own reading reports the error
        if findings:
            bad += 1
            if bad <= limit or strict:
                report_findings(findings, strict)
        if rec.label and path.parent != Path(folder) and rec.label != path.parent.name:
            relabelled.append(f"{path.relative_to(folder)} is {rec.label!r}")
    if bad > limit:
        warn(f"{folder}: {bad - limit} more recording(s) have warnings; see "
             f"'esec validate {folder}'")
    if relabelled:
        # Format spec "Files": the label wins over the folder name; a mismatch is said.
        more = f" and {len(relabelled) - 3} more" if len(relabelled) > 3 else ""
        warn(f"{folder}: {len(relabelled)} recording(s) labelled unlike their class folder "
             f"(the label counts): {'; '.join(relabelled[:3])}{more}")


# ---------------------------------------------------------------- progress


@contextlib.contextmanager
def terminal_progress() -> Iterator[ProgressCallback | None]:
    """A progress callback that draws rich bars (with elapsed time and an estimate of the
    time left) on stderr when stderr is a terminal; ``None`` otherwise. Library loops that
    were given no callback report to it too (:func:`esec.fileio.progress_to`)."""
    if not is_terminal(sys.stderr):
        with progress_to(None):
            yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TaskID,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    # The counts and times must fit an 80-column terminal: the description (often a long
    # path) gives way, cut in the middle, and the bar shrinks.
    bars = Progress(
        TextColumn("{task.description}"), BarColumn(bar_width=20), MofNCompleteColumn(),
        TextColumn("elapsed"), TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
        console=Console(stderr=True), transient=True,
    )
    tasks: dict[str, TaskID] = {}

    def callback(label: str, done: int, total: int) -> None:
        if label not in tasks:
            tasks[label] = bars.add_task(_short_label(label), total=total)
        bars.update(tasks[label], completed=done, total=total)

    start = time.monotonic()
    with bars, progress_to(callback):
        yield callback
    del start


def _short_label(label: str, width: int = 32) -> str:
    """A progress label of at most ``width`` characters: a path in it keeps its last
    parts ("reading .../task_1_k_cooking/take_0")."""
    if len(label) <= width:
        return label
    verb, _, rest = label.partition(" ")
    parts = rest.split("/")
    keep = parts[-1]
    for part in reversed(parts[:-1]):
        if len(verb) + len(keep) + len(part) + 6 > width:
            break
        keep = f"{part}/{keep}"
    short = f"{verb} .../{keep}" if "/" in rest else label
    return short if len(short) <= width else shorten(short, width)


# ---------------------------------------------------------------- common options


def json_option(help_text: str = "print JSON") -> Callable[[F], F]:
    return click.option("--json", "as_json", is_flag=True, help=help_text)


def workers_option(f: F) -> F:
    return click.option("--workers", type=click.IntRange(min=1), default=None, metavar="N",
                        help="processes for extraction (default: number of cores)")(f)


@dataclass(frozen=True)
class Tuning:
    """The parameter profile and the overrides given on the command line."""

    profile: str = DEFAULT_PROFILE
    overrides: tuple[str, ...] = ()
    min_hold: int | None = None

    def params(self) -> Params:
        """The profile, then ``--min-hold``, then every ``--param`` (unknown names and bad
        values are errors naming the option)."""
        if self.profile not in PROFILES:
            raise ParameterError(
                f"--profile: expected one of {', '.join(PROFILES)}, got {self.profile!r}"
            )
        params = PROFILES[self.profile]
        if self.min_hold is not None:
            if self.min_hold < 1:
                raise ParameterError(
                    f"--min-hold: expected an integer >= 1, got {self.min_hold}"
                )
            params = params.with_(min_hold_frames=self.min_hold)
        types = {f.name: f.type for f in fields(Params)}
        changes: dict[str, object] = {}
        for item in self.overrides:
            key, sep, text = item.partition("=")
            key = key.strip()
            if not sep or not key:
                raise ParameterError(f"--param: expected NAME=VALUE, got {item!r}")
            if key not in types:
                import difflib

                near = difflib.get_close_matches(key, list(types), n=3, cutoff=0.6)
                raise ParameterError(
                    f"--param: unknown parameter {key!r}; did you mean "
                    f"{' or '.join(near)}?" if near else
                    f"--param: unknown parameter {key!r}; expected one of "
                    f"{', '.join(sorted(types))}"
                )
            kind = str(types[key])
            try:
                value: object = (int(text) if kind == "int" else float(text)
                                 if kind == "float" else text)
            except ValueError:
                raise ParameterError(
                    f"--param {key}: expected a {kind}, got {text!r}"
                ) from None
            changes[key] = value
        return params.with_(**changes) if changes else params


def params_setup(profile: str, params: Params) -> dict[str, object]:
    """What a report records about its parameters: the profile's name and every parameter
    whose value differs from the default (``Params()``), with its value."""
    return {"profile": profile, "parameters": changed_parameters(params)}


def tuning_options(min_hold: bool = True, profile: str = DEFAULT_PROFILE) -> Callable[[F], F]:
    """``--profile NAME``, ``--param NAME=VALUE`` (repeatable) and ``--min-hold N``; the
    command receives them as ``tuning: Tuning``."""

    def decorate(f: F) -> F:
        @functools.wraps(f)
        def wrapper(*args: Any, **kw: Any) -> Any:
            kw["tuning"] = Tuning(kw.pop("profile"), tuple(kw.pop("param")),
                                  kw.pop("min_hold", None))
            return f(*args, **kw)

        opts = [
            click.option("--profile", default=profile, metavar="NAME", show_default=True,
                         help=f"parameter profile: {', '.join(PROFILES)}"),
            click.option("--param", multiple=True, metavar="NAME=VALUE",
                         help="override one threshold of the profile (lengths in metres, "
                         "times in seconds; the names: esec.Params), e.g. "
                         "contact_tolerance=0.01 (repeatable)"),
        ]
        if min_hold:
            opts.append(click.option(
                "--min-hold", type=int, default=None, metavar="N",
                help="temporal filter: accept a relation change once it held N frames"))
        out: Any = wrapper
        for opt in reversed(opts):
            out = opt(out)
        return out  # type: ignore[no-any-return]

    return decorate


# ---------------------------------------------------------------- the action library


@dataclass(frozen=True)
class LibrarySource:
    """Which library of ideal chains a command uses: the packaged 35 actions (``folder``
    None) or a folder of ``.esec`` files."""

    folder: str | None = None

    def actions(self) -> dict[str, Any]:
        from esec.library import load_library, read_library

        return load_library() if self.folder is None else read_library(self.folder)

    def chains(self) -> list[Any]:
        """The chains in library (number) order."""
        return [a.chain for a in self.actions().values()]

    def describe(self) -> str:
        return "the packaged library" if self.folder is None else f"`{self.folder}`"


_BUILTIN = "\0builtin"


def library_folder_option(f: F) -> F:
    """``--library-dir DIR`` (a folder of ``.esec`` files) and ``--library`` (the packaged
    35 actions, the default). The old spelling ``--library DIR`` still works, with a
    deprecation warning. The command receives ``library: LibrarySource``."""

    @functools.wraps(f)
    def wrapper(*args: Any, **kw: Any) -> Any:
        old, folder = kw.pop("library"), kw.pop("library_dir")
        if old not in (None, _BUILTIN):
            deprecated("--library DIR", "--library-dir DIR")
            if folder is not None:
                raise ParameterError("give either --library-dir DIR or --library, not both")
            folder = old
        elif old == _BUILTIN and folder is not None:
            raise ParameterError("give either --library-dir DIR or --library, not both")
        kw["library"] = LibrarySource(folder)
        return f(*args, **kw)

    out: Any = click.option(
        "--library-dir", metavar="DIR", default=None,
        help="folder of .esec action files instead of the packaged library of 35 actions")(
            wrapper)
    out = click.option(
        "--library", is_flag=False, flag_value=_BUILTIN, default=None, metavar="",
        help="the packaged library of 35 actions (the default)")(out)
    return out  # type: ignore[no-any-return]


# ---------------------------------------------------------------- real tracker output


@dataclass(frozen=True)
class Source:
    """How to read input that is not a recording file: a take folder of a real data set
    (``--from``) and the reader's options."""

    fmt: str | None = None
    fps: float = 30.0
    units: str = "auto"
    up: str = "-y"
    classes: str | None = None
    hand: str | None = None
    exclude_other_hand: bool = False

    def class_names(self) -> tuple[str, ...] | None:
        if not self.classes:
            return None
        path = Path(self.classes)
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise ParameterError(f"--classes {path}: cannot read: {exc.strerror}") from None
        except json.JSONDecodeError as exc:
            raise ParameterError(
                f"--classes {path}: line {exc.lineno}, column {exc.colno}: invalid JSON: "
                f"{exc.msg}"
            ) from None
        if not isinstance(doc, list) or not all(isinstance(c, str) and c for c in doc):
            raise ParameterError(f"--classes {path}: expected a JSON list of class names")
        return tuple(doc)

    def take(self, path: str | Path, params: Params | None = None) -> Any:
        """Read the take at ``path`` with the reader named by ``--from``."""
        from esec.readers import FORMATS

        classes = self.class_names()
        if self.fmt == "kit-bimanual":
            from esec.readers.kit import KIT_CLASSES, read_kit_take

            return read_kit_take(path, fps=self.fps, units=self.units, up=self.up,
                                 classes=classes or KIT_CLASSES, params=params)
        if self.fmt == "maniac":
            from esec.readers.maniac import read_maniac_take

            return read_maniac_take(path, fps=self.fps, units=self.units, up=self.up,
                                    params=params)
        raise ParameterError(f"--from: expected one of {', '.join(FORMATS)}, got {self.fmt!r}")

    def hand_id(self, take: Any, params: Params | None) -> str:
        from esec.episodes import hand_of_take

        try:
            return hand_of_take(take, self.hand, params)
        except ParameterError as exc:
            raise ParameterError(f"--{exc}") from None

    def recording(self, path: str | Path, params: Params | None = None,
                  repairs: bool = True) -> tuple[Any, Any]:
        """The take at ``path`` as one recording whose Hand is ``--hand`` (default the
        right hand); the other hand is an ordinary object unless ``--exclude-other-hand``.
        Returns ``(take, recording)``; with ``repairs`` the reader's repairs are noted on
        stderr (:func:`report_repairs`; a command reading many takes notes them at once)."""
        from esec.episodes import recording_of_take

        take = self.take(path, params)
        hid = self.hand_id(take, params)  # a wrong --hand: its one error line, no notes
        if repairs:
            report_repairs([take])
        return take, recording_of_take(take, hid, exclude_other_hand=self.exclude_other_hand,
                                       params=params)


def source_options(hand: bool = True) -> Callable[[F], F]:
    """The options of the real-data readers (``--from`` and how to read it); the command
    receives ``source: Source``. With ``hand=False`` the command declares ``--hand``
    itself (and passes it on as it sees fit)."""
    from esec.readers import FORMATS

    def decorate(f: F) -> F:
        @functools.wraps(f)
        def wrapper(*args: Any, **kw: Any) -> Any:
            kw["source"] = Source(
                kw.pop("source_format"), kw.pop("fps"), kw.pop("units"), kw.pop("up"),
                kw.pop("classes"), kw.pop("hand") if hand else kw.get("hand"),
                kw.pop("exclude_other_hand"),
            )
            return f(*args, **kw)

        opts = [
            click.option("--from", "source_format", type=click.Choice(FORMATS), default=None,
                         help="read a take folder of this layout instead of a recording file"),
            click.option("--fps", type=float, default=30.0, show_default=True,
                         help="frame rate of the take"),
            click.option("--units", type=click.Choice(("auto", "m", "mm")), default="auto",
                         help="units of the take's coordinates (auto: millimetres by "
                         "magnitude)"),
            click.option("--up", default="-y", metavar="AXIS",
                         help="up axis of the take (-y: camera frame, the default; or auto)"),
            click.option("--classes", metavar="FILE",
                         help="JSON list of class names by class index (KIT variants differ)"),
        ]
        if hand:
            opts.append(click.option("--hand", metavar="SIDE|ID",
                                     help="the hand of a take: right, left or an object id"))
        opts.append(click.option("--exclude-other-hand", is_flag=True,
                                 help="leave the other hand out instead of treating it as "
                                 "an object"))
        out: Any = wrapper
        for opt in reversed(opts):
            out = opt(out)
        return out  # type: ignore[no-any-return]

    return decorate


def take_folders(src: str | Path, fmt: str) -> list[Path]:
    """The take folders under ``src``: ``src`` itself when it is a take, else every folder
    below it that is one (KIT: has ``3d_objects/``; MANIAC: has ``*_pc.pcd`` files)."""
    root = Path(src)
    if fmt == "kit-bimanual":
        from esec.readers.kit import kit_take_folders

        return kit_take_folders(root)  # siblings such as spatial_relations are not takes
    if not root.is_dir():
        what = "no such folder" if not root.exists() else "not a folder"
        raise DatasetError(f"{root}: {what}; expected a take folder or a folder of takes")

    def is_take(p: Path) -> bool:
        if fmt == "kit-bimanual":
            return (p / "3d_objects").is_dir() or any(p.glob("frame_*.json"))
        return any(p.glob("*_pc.pcd"))

    if is_take(root):
        return [root]
    found = sorted(p for p in root.rglob("*") if p.is_dir() and p.name != "3d_objects"
                   and is_take(p))
    if not found:
        raise DatasetError(f"{root}: no {fmt} take folders in it")
    return found


def ground_truth_path(gt: str | Path, take: Path, root: Path) -> Path:
    """The ground-truth file of ``take``: ``gt`` itself when it is a file, else
    ``gt/<the take's path>.json`` for the longest tail of the take's path that exists (the
    data set mirrors ``subject_1/task_1_k_cooking/take_0`` in both trees), so that ``gt``
    may be the ground-truth root or any folder below it."""
    from esec.readers.kit import kit_ground_truth_file

    del root  # the take's own path, as given and with links resolved, is matched
    return kit_ground_truth_file(gt, take)


# ---------------------------------------------------------------- key-frame graphs

#: Options that do not apply to key-frame graphs (``--from maniac-graph``) and why.
GRAPH_REFUSED: Final = (
    ("fps", "--fps", "a KeyFrame ID is a video frame number"),
    ("units", "--units", "the graph's centroids are in metres"),
    ("up", "--up", "the graph's centroids are in the camera frame"),
    ("classes", "--classes", "ReplaceObject names the classes"),
    ("exclude_other_hand", "--exclude-other-hand", "a key-frame graph has one hand track"),
    ("min_hold", "--min-hold", "key frames are events already: no temporal filter"),
    ("profile", "--profile", "no profile changes the thresholds key frames use "
     "(movement_threshold, distance_threshold, neighbour_radius: set them with --param)"),
    ("strict", "--strict", "key-frame graphs have no plausibility warnings"),
    ("workers", "--workers", "key-frame graphs are read in one process"),
)


def refuse_for_graphs(source: Source, extra: Sequence[tuple[str, str, str]] = ()) -> None:
    """With ``--from maniac-graph``, an option given that key-frame graphs do not use is
    one error line (it would be silently ignored)."""
    if source.fmt != "maniac-graph":
        return
    for name, opt, why in (*GRAPH_REFUSED, *extra):
        if given(name):
            raise ParameterError(f"{opt} does not apply with --from maniac-graph: {why}")


#: Parameters that act on chains already made (the denoiser, the prediction rules, the
#: grammar): the others act on extraction, which a converted chain folder has behind it.
_CHAIN_PARAM_PREFIXES: Final = ("denoise_", "grammar_", "prediction_", "hmm_")
_CHAIN_PARAMS: Final = frozenset({"floor_quantile", "similarity_floor"})


def refuse_for_chain_folders(folders: Sequence[str | None], tuning: Tuning) -> None:
    """A folder of converted chains (``esec convert --from maniac-graph``) was extracted
    when it was converted: ``--profile``, ``--min-hold`` and extraction ``--param`` names
    would be silently ignored, so each is one error line."""
    from esec.keyframes import is_chain_folder

    chain_folders = [f for f in folders if f and Path(f).is_dir() and is_chain_folder(f)]
    if not chain_folders:
        return
    where = chain_folders[0]
    again = "convert again with it (esec convert SRC --from maniac-graph --param ...)"
    if tuning.min_hold is not None:
        raise ParameterError(f"--min-hold does not apply to {where}: it holds converted "
                             f"chains; {again}")
    if given("profile"):
        raise ParameterError(f"--profile does not apply to {where}: it holds converted "
                             f"chains; {again}")
    for item in tuning.overrides:
        key = item.partition("=")[0].strip()
        if key and key not in _CHAIN_PARAMS and not key.startswith(_CHAIN_PARAM_PREFIXES):
            raise ParameterError(f"--param {key} does not apply to {where}: it holds "
                                 f"converted chains, extracted then; {again}")


def graph_hand(hand: str | None) -> tuple[str, ...] | None:
    """``--hand ID[,ID...]`` of a key-frame graph: the segment ids merged into the hand
    track."""
    if hand is None:
        return None
    ids = tuple(h.strip() for h in hand.split(","))
    if not all(ids):
        raise ParameterError(f"--hand: expected segment ids separated by commas, got {hand!r}")
    return ids


def warn_graph(source: str, warnings: Sequence[str]) -> None:
    """The warnings of a key-frame graph's extraction (an unsure hand), naming it."""
    for w in warnings:
        warn(f"{source}: {w}")


def graph_samples(folder: str, params: Params, hand: tuple[str, ...] | None = None
                  ) -> list[Any]:
    """The samples of the demonstrations of a MANIAC data set folder; the folders skipped
    (no GraphML.xml) named in one warning and the unsure hands warned."""
    from esec.readers.maniac_graph import incomplete_folders

    skipped = incomplete_folders(folder)
    if skipped:
        shown = ", ".join(str(p) for p in skipped[:10])
        more = f" and {len(skipped) - 10} more" if len(skipped) > 10 else ""
        warn(f"{folder}: skipped {len(skipped)} folder(s) without a GraphML.xml demonstration:"
             f" {shown}{more}")
    from esec.fileio import Progress
    from esec.keyframes import sample_from_graph
    from esec.readers.maniac_graph import demonstration_folders, read_keyframe_graph

    folders = demonstration_folders(folder)
    out: list[Any] = []
    bad: list[EsecError] = []
    bar = Progress(len(folders), f"reading {folder}")
    try:
        for f in folders:
            try:
                out.append(sample_from_graph(read_keyframe_graph(f), params, hand))
            except EsecError as exc:  # every bad demonstration named, not only the first
                bad.append(exc)
            bar.advance()
    finally:
        bar.close()
    if bad:
        for first in bad[:-1]:
            print(f"esec: error: {first}", file=sys.stderr, flush=True)
        raise bad[-1]
    for s in out:
        warn_graph(s.name, s.meta.get("warnings", ()))
    return out


# ---------------------------------------------------------------- training data


def training_samples(train: str | None, library: bool, library_dir: str | None,
                     params: Params, workers: int | None, strict: bool = False,
                     fmt: str | None = None) -> list[Any]:
    """Samples to train a nearest-chain model on: the labelled recordings of ``--train
    DIR`` (its MANIAC demonstrations with ``fmt`` ``maniac-graph``), the packaged library's
    ideal chains (``--library``) and/or a folder of ``.esec`` chains (``--library-dir DIR``)."""
    from esec.learn.samples import library_samples, samples_from_dataset

    out: list[Any] = []
    from esec.keyframes import is_chain_folder, samples_from_chain_folder

    if train and fmt == "maniac-graph":
        out.extend(graph_samples(train, params))
    elif train and is_chain_folder(train):  # esec convert --from maniac-graph wrote it
        out.extend(samples_from_chain_folder(train))
    elif train:
        check_dataset(train, strict)
        out.extend(samples_from_dataset(train, params, workers))
    if library:
        out.extend(library_samples())
    if library_dir:
        out.extend(folder_library_samples(library_dir))
    return out


def chain_model(sec: bool, denoise: str, params: Params, samples: Sequence[Any],
                rule: str = "calibrated", target_precision: float = 0.95,
                alignment: str = "dtw") -> Any:
    """The nearest-chain recogniser (ESEC or SEC, with a grammar denoiser) fitted on
    ``samples`` with the prediction ``rule`` and the column ``alignment``; an error when
    there are none."""
    from esec.learn.registry import chain_method

    if not samples:
        raise ParameterError(
            "expected training data: --train DIR, --library, --library-dir DIR, or several"
        )
    classes = sorted({str(s.label) for s in samples})
    if len(classes) == 1:
        # --train pointed at one class' folder is an easy slip (newuser6): every answer
        # would be that class (or "unknown"), early and sure.
        warn(f"the training data holds one class only ({classes[0]}): every answer is that "
             "class or unknown; --train takes the folder that holds the class folders")
    return chain_method("sec" if sec else "esec", denoise, params, rule,
                        target_precision, alignment).fit(list(samples))


def alignment_option(f: F) -> F:
    """``--alignment dtw|position``: how the columns of two chains are paired
    (``esec.compare.ALIGNMENTS``)."""
    return click.option(
        "--alignment", type=click.Choice(["dtw", "position"]), default="dtw",
        show_default=True,
        help="compare chains with their columns aligned by dynamic time warping, or by "
        "position (the thesis' eq. 3-5)")(f)


def rule_options(f: F) -> F:
    """``--rule thesis|calibrated``, ``--target-precision P`` of the early prediction
    (``esec.learn.predict``) and ``--alignment``."""
    f = alignment_option(f)
    f = click.option(
        "--target-precision", type=float, default=0.95, metavar="P", show_default=True,
        help="calibrated rule: the share of decisions that must be right in "
        "cross-validation on the training data (a fraction)")(f)
    return click.option(
        "--rule", type=click.Choice(["calibrated", "thesis"]), default="calibrated",
        show_default=True,
        help="early decision: a calibrated belief reaching the threshold for the target "
        "precision (needs 2+ training recordings per class), or the thesis' rule (§4.10)")(f)


def folder_library_samples(folder: str) -> list[Any]:
    """The ideal chains of a folder of ``.esec`` files as training samples (as
    :func:`esec.learn.samples.library_samples` does for the packaged library)."""
    from esec.learn.samples import Sample
    from esec.library import read_library

    out = []
    for name, act in read_library(folder).items():
        n = act.chain.n_columns
        out.append(Sample(f"library:{name}", name, act.chain, 0, max(0, n - 1), n, 1.0))
    return out
