"""``esec study serve|analyse|export|import``: the chapter-5 human prediction study.

``serve`` runs it in the browser (loopback by default) and writes every trial to SQLite;
``export`` and ``import`` move trials to and from the thesis' results files (Fig. 5.6, one
file per participant); ``analyse`` computes predictability, removal of low performers,
learning effect, histograms and the human decision column against ESEC's (Figs. 5.7-5.15).
"""

from __future__ import annotations

from pathlib import Path

import click

from esec.cli._common import (
    Tuning,
    emit_json,
    json_option,
    output_file,
    output_folder,
    print_table,
    terminal_progress,
)
from esec.cli._common import tuning_options as _tuning_options
from esec.errors import ParameterError

__all__ = ["register"]


@click.group("study", short_help="the human prediction study: serve, export, import, analyse")
def study() -> None:
    """The chapter-5 study: participants watch cube scenes, press a key the moment they
    know the action and name it; their predictability is compared with ESEC's."""


@study.command("serve", short_help="run the study in the browser, trials into SQLite")
@click.option("--scenes", required=True, metavar="DIR",
              help="the scenes: labelled recordings, one sub-folder per action")
@click.option("--db", required=True, metavar="FILE", help="SQLite database (created if missing)")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="address to listen on (loopback: this machine only)")
@click.option("--port", type=int, default=8000, show_default=True, help="0 picks a free port")
def serve(scenes: str, db: str, host: str, port: int) -> int:
    """Run the study: training (one scene per action, its name highlighted), then the test
    scenes in an order drawn per participant; /researcher shows everyone's progress."""
    from esec.study import SceneCatalogue, StudyStore
    from esec.study.server import study_app
    from esec.viz.serve import check_port, run_app

    check_port(port)
    if not Path(db).is_file():
        output_file(db, "--db")
    catalogue = SceneCatalogue(scenes)
    store = StudyStore(db)
    click.echo(f"{len(catalogue.scenes)} scenes, {len(catalogue.actions)} actions; "
               f"database {db}; Ctrl-C stops", err=True)
    run_app(study_app(catalogue, store), host, port,
            announce=lambda line: click.echo(line, err=True))
    return 0


@study.command("export", short_help="database to results files (thesis Fig. 5.6)")
@click.option("--db", required=True, metavar="FILE", help="the study's SQLite database")
@click.option("--out", required=True, metavar="DIR",
              help="folder for the results files (made if missing; the folder above it must "
              "exist)")
def export(db: str, out: str) -> int:
    """Write one results file per participant (thesis Fig. 5.6 lines)."""
    from esec.fileio import all_or_nothing
    from esec.study import StudyStore, write_results_dir

    _existing(db, "--db")
    output_folder(out, "--out")
    trials = StudyStore(db).trials()
    with all_or_nothing():
        paths = write_results_dir(out, trials)
    click.echo(f"wrote {len(trials)} trials of {len(paths)} participants to {out}")
    return 0


@study.command("import", short_help="results files (thesis Fig. 5.6) into a database")
@click.argument("results", metavar="RESULTS_DIR")
@click.option("--scenes", required=True, metavar="DIR", help="the scenes the files refer to")
@click.option("--db", required=True, metavar="FILE", help="SQLite database (created if missing)")
def import_(results: str, scenes: str, db: str) -> int:
    """Read results files (one per participant, thesis Fig. 5.6) into a database."""
    from esec.study import SceneCatalogue, StudyStore, read_results_dir

    if not Path(db).is_file():
        output_file(db, "--db")
    trials = read_results_dir(results, SceneCatalogue(scenes))  # all checked before writing
    n = StudyStore(db).import_trials(trials)
    click.echo(f"imported {n} trials into {db}")
    return 0


def _existing(path: str, option: str) -> None:
    if not Path(path).is_file():
        raise ParameterError(f"{option} {path}: no such file")


@study.command("analyse", short_help="predictability, removal, learning, decision columns")
@click.argument("results", metavar="[RESULTS_DIR]", required=False)
@click.option("--db", metavar="FILE", default=None, help="the study's SQLite database")
@click.option("--scenes", required=True, metavar="DIR", help="the study's scenes")
@click.option("--train", metavar="DIR", default=None,
              help="labelled recordings (not the scenes) to train ESEC on: adds ESEC's "
                   "decisions and predictability beside the humans'")
@click.option("--motor-time", type=float, default=0.3, show_default=True, metavar="S",
              help="motor reaction time subtracted from every answer (0: uncorrected)")
@click.option("--removal-iqr-factor", type=float, default=3.0, show_default=True,
              help="low performers: error rate above Q3 + this × IQR ...")
@click.option("--removal-min-excess", type=float, default=0.10, show_default=True,
              help="... and at least this much (a fraction) above Q3")
@json_option()
@click.option("--report", metavar="DIR", default=None,
              help="write markdown with the plots into this folder (made if missing; the "
              "folder above it must exist)")
@_tuning_options()
def analyse(results: str | None, db: str | None, scenes: str, train: str | None,
            motor_time: float, removal_iqr_factor: float, removal_min_excess: float,
            as_json: bool, report: str | None, tuning: Tuning) -> int:
    """Analyse the study from its database (--db) or a folder of results files."""
    from esec.study import SceneCatalogue, StudyStore, read_results_dir
    from esec.study.analysis import AnalysisParams
    from esec.study.analysis import analyse as run_analysis
    from esec.study.scenes import check_scene_ids

    if (db is None) == (results is None):
        raise ParameterError("expected --db FILE or RESULTS_DIR (one of them)")
    for option, value in (("--motor-time", motor_time), ("--removal-iqr-factor",
                          removal_iqr_factor), ("--removal-min-excess", removal_min_excess)):
        if not value >= 0 or value == float("inf"):
            raise ParameterError(f"{option}: expected a number >= 0, got {value}")
    if report is not None:
        output_folder(report, "--report")
    params = AnalysisParams(motor_time, removal_iqr_factor, removal_min_excess)
    chain_params = tuning.params()
    catalogue = SceneCatalogue(scenes)
    if db is not None:
        _existing(db, "--db")
        trials = StudyStore(db).trials()
        check_scene_ids(catalogue, sorted({t.scene for t in trials}))
        source = db
    else:
        assert results is not None
        trials = read_results_dir(results, catalogue)
        source = results
    with terminal_progress() as progress:
        model = None
        if train is not None:
            from esec.viz.predict import train_classifier

            model = train_classifier(train, chain_params)
        result = run_analysis(trials, catalogue, params, model, chain_params, progress)
    if report is not None:
        from esec.fileio import all_or_nothing
        from esec.study.report import write_study_report

        with all_or_nothing():
            path = write_study_report(result, report, source)
        click.echo(f"report: {path}", err=as_json)
    if as_json:
        emit_json(result.to_dict(), indent=1, fractions=True)
        return 0

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{v:.1f}"

    rows = []
    for a in result.actions:
        r = result.per_action[a]
        acc = None if r["accuracy"] is None else 100 * r["accuracy"]
        row = [a, r["trials"], pct(acc), pct(r["predictability_mean"]),
               pct(r["predictability_median"])]
        if result.esec is not None:
            row.append(pct(result.esec[a]["predictability_median"]))
        rows.append(row)
    total = ["all", sum(int(r[1]) for r in rows), "", pct(result.predictability_mean),
             pct(result.predictability_median)]
    header = ["action", "trials", "accuracy %", "mean", "median"]
    if result.esec is not None:
        header.append("ESEC median")
        total.append("")
    print_table(header, [*rows, total],
                title=f"{len(result.participants)} participants kept, removed: "
                      f"{', '.join(result.removed) or 'none'}; motor time {motor_time} s")
    return 0


def register(group: click.Group) -> None:
    group.add_command(study)
