"""``esec classify``, ``esec predict`` and ``esec evaluate``: recognition and prediction of
actions from recordings (thesis §4.9, §4.10, §5.3-5.4; chapter 5)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from esec.cli._common import (
    Source,
    Tuning,
    alignment_option,
    chain_model,
    check_dataset,
    each_file,
    emit_json,
    fail_unless_applies,
    given,
    graph_hand,
    graph_samples,
    ground_truth_path,
    json_option,
    output_file,
    params_setup,
    plot_path,
    read_checked,
    refuse_for_chain_folders,
    refuse_for_graphs,
    refuse_reader_options,
    report_repairs,
    rule_options,
    source_options,
    split_list,
    strict_option,
    take_folders,
    terminal_progress,
    training_samples,
    tuning_options,
    warn,
    warn_graph,
    with_errors,
    workers_option,
)
from esec.errors import DatasetError, ParameterError
from esec.params import Params

if TYPE_CHECKING:  # the CLI imports the learner only when a command runs
    from esec.learn.predict import Prediction

__all__ = ["register"]

F = Callable[..., Any]


def _hand_of(sample: Any, source: Source) -> dict[str, Any]:
    """``{"hand": id}`` for a take read with --from (which hand its chain follows; the
    hand's segment ids of a key-frame graph), else nothing: a recording file declares or
    infers its own."""
    if source.fmt == "maniac-graph" or sample.name.endswith(".chain.json"):
        return {"hand": ",".join(sample.meta.get("hand", ()))}  # a key-frame chain
    return {"hand": sample.chain.roles.get("hand")} if source.fmt else {}


def _named(row: Mapping[str, Any]) -> str:
    return str(row["file"]) + (f" [hand {row['hand']}]" if row.get("hand") else "")


def _query(path: str, params: Params, source: Source, strict: bool) -> Any:
    from esec.learn.samples import query_from_recording

    if source.fmt == "maniac-graph":
        from esec.keyframes import sample_from_graph
        from esec.readers.maniac_graph import label_from_folder, read_keyframe_graph

        # The folder's label names the query; it is not used to classify it.
        label = label_from_folder(Path(path).resolve()) or "unlabelled"
        s = sample_from_graph(read_keyframe_graph(path, label=label), params,
                              graph_hand(source.hand))
        warn_graph(path, s.meta.get("warnings", ()))
        return s
    from esec.keyframes import CHAIN_SUFFIX, sample_from_chain_file

    if not source.fmt and path.endswith(CHAIN_SUFFIX):  # from convert --from maniac-graph
        return sample_from_chain_file(path)
    rec = source.recording(path, params)[1] if source.fmt else read_checked(path, strict, params)
    return query_from_recording(rec, params)


def _graphs_against_library(source: Source, library: bool, library_dir: str | None,
                            sec: bool) -> None:
    """A key-frame chain (no static rows) against the ideal chains (full ESECs) compares
    only as SECs: say so in the user's terms before anything is read."""
    if source.fmt == "maniac-graph" and (library or library_dir) and not sec:
        opt = "--library" if library else "--library-dir"
        raise ParameterError(
            f"{opt} holds full ESECs and the chain of a key-frame graph has no static rows "
            "(kind sec+dsr): add --sec to compare the touch rows only, or train on "
            "key-frame graphs alone (--train DIR)")


def _recogniser_options(f: F) -> F:
    """The options classify and predict share."""
    for opt in reversed([
        click.option("--train", metavar="DIR", help="data set folder of labelled recordings"),
        click.option("--library", is_flag=True,
                     help="also train on the packaged library's 35 ideal chains"),
        click.option("--library-dir", metavar="DIR",
                     help="also train on the ideal chains of a folder of .esec files"),
        click.option("--sec", is_flag=True, help="use the SEC (touch rows only)"),
        click.option("--denoise", default="none", metavar="M",
                     help="grammar denoising: none, greedy (thesis) or viterbi"),
        tuning_options(),
        workers_option,
        json_option(),
        source_options(),
        strict_option,
    ]):
        f = opt(f)
    return f


@click.command("classify", short_help="classify recordings by their nearest chain")
@click.argument("recordings", nargs=-1, required=True, metavar="RECORDING...")
@_recogniser_options
@alignment_option
def classify(recordings: tuple[str, ...], train: str | None, library: bool,
             library_dir: str | None, sec: bool, denoise: str, tuning: Tuning,
             workers: int | None, as_json: bool, source: Source, strict: bool,
             alignment: str) -> int:
    """Classify each recording (or take folder, with --from) as the action whose chain is
    most similar to its own: the chains of --train DIR's labelled recordings and/or the
    ideal chains of the library (thesis §4.9). JSON: one object per recording with the
    best label, its similarity and the similarity to every class (fractions, as in every
    --json; the text shows percent). A file that
    cannot be read gets its one error line and the others go on (exit status 2; in the
    JSON list it is {"file": ..., "error": ...})."""
    refuse_reader_options(source)
    refuse_for_graphs(source)
    refuse_for_chain_folders([train], tuning)
    _graphs_against_library(source, library, library_dir, sec)
    params = tuning.params()
    with terminal_progress():
        # Whole-chain classification uses no prediction rule: none is fitted.
        model = chain_model(sec, denoise, params, training_samples(
            train, library, library_dir, params, workers, strict, source.fmt), rule="thesis",
            alignment=alignment)
        out: list[dict[str, Any]] = []
        failed: dict[int, str] = {}
        for path, query in each_file(recordings, lambda p: _query(p, params, source, strict),
                                     failed):
            if query.chain.n_columns < 2:
                # One column is the starting scene: the nearest class only shares a start.
                warn(f"{path}: no event (the chain has one column): its answer is "
                     "the class whose starting scene is most alike, not an action seen")
            result = model.classification(query)
            out.append({
                "file": path,
                **_hand_of(query, source),
                "label": result.label,
                "similarity": round(result.similarity, 4),
                "scores": {k: round(v, 4) for k, v in result.scores.items()},
            })
    if not out:
        return 2  # every file failed: its error lines are the whole answer
    if as_json:
        emit_json(with_errors(out, failed, recordings), fractions=True)
    else:
        for row in out:
            # The runner-up says how close the call was.
            rest = sorted(((v, k) for k, v in row["scores"].items() if k != row["label"]),
                          reverse=True)
            nxt = f"; next {rest[0][1]} {rest[0][0]:.1f}%" if rest else ""
            tied = sorted(k for v, k in rest if v == row["similarity"])
            if tied:  # an equal score: the answer is one of several, say so
                nxt = f"; a tie with {', '.join(tied)}"
            print(f"{_named(row)}: {row['label']} ({row['similarity']:.1f}% similar{nxt})")
    return 2 if failed else 0


@click.command("predict", short_help="predict recordings' actions online, as early as possible")
@click.argument("recordings", nargs=-1, required=True, metavar="RECORDING...")
@_recogniser_options
@rule_options
def predict(recordings: tuple[str, ...], train: str | None, library: bool,
            library_dir: str | None, sec: bool, denoise: str, tuning: Tuning,
            workers: int | None, as_json: bool, source: Source, strict: bool, rule: str,
            target_precision: float, alignment: str) -> int:
    """Replay each recording frame by frame and name its action as early as possible.

    The default --rule calibrated keeps a probability per trained class after every event
    column and decides once the top one reaches the threshold that cross-validation on the
    training data fitted for --target-precision; until then the answer is "not yet", and
    "unknown" when no trained action is similar enough. --rule thesis decides as soon as
    the chain so far leaves one candidate class (thesis §4.10). Reports the decision frame
    and column, the prediction power P_F (eq. 7) and the frame from which the running best
    guess stayed on the decided label ("stable from frame"). JSON (docs/json-output.md;
    shares and powers as fractions): one object for one recording, a list of them for
    several; each carries the belief trajectory (frame, column, probabilities). A file
    that cannot be read gets its one error line and the others go on (exit status 2; in
    the JSON list it is {"file": ..., "error": ...})."""
    refuse_reader_options(source)
    refuse_for_graphs(source)
    refuse_for_chain_folders([train], tuning)
    _graphs_against_library(source, library, library_dir, sec)
    fail_unless_applies(given("target_precision"), "--target-precision", rule == "calibrated",
                        "with --rule calibrated")
    if rule == "calibrated" and train is None and not library and not library_dir:
        raise click.UsageError(
            "expected training data: --train DIR (labelled recordings, 2+ per action), or "
            "--library/--library-dir with --rule thesis")
    if rule == "calibrated" and train is None:
        # The ideal chains are one per action: nothing to cross-validate a belief on.
        raise click.UsageError(
            "--rule calibrated (the default) fits its belief by cross-validation on labelled "
            "recordings (2+ per action), and --library/--library-dir give one ideal chain per "
            "action: add --train DIR, or use --rule thesis")
    params = tuning.params()
    docs = []
    why: dict[str, str] = {}
    with terminal_progress():
        model = chain_model(sec, denoise, params, training_samples(
            train, library, library_dir, params, workers, strict, source.fmt),
            rule, target_precision, alignment)
        cal = model.predictor_.calibration_
        failed: dict[int, str] = {}
        for path, s in each_file(recordings, lambda f: _query(f, params, source, strict),
                                 failed):
            p = model.predict_early(s)
            why[path] = _why_unknown(p, getattr(model.predictor_, "floors_", None))
            doc: dict[str, Any] = {"file": path, **_hand_of(s, source)}
            for key, value in p.to_dict().items():
                doc[key] = value
                if key == "belief_threshold":  # the command's setting, after the threshold
                    doc["target_precision"] = target_precision if cal is not None else None
            docs.append(doc)
    if not docs:
        return 2  # every file failed: its error lines are the whole answer
    if as_json:
        listed = with_errors(docs, failed, recordings)
        emit_json(listed[0] if len(recordings) == 1 else listed, fractions=True)
        return 2 if failed else 0
    if cal is not None and cal.cv_precision is None:
        warn(f"calibrated rule: no belief threshold reached the target precision "
             f"{target_precision} in cross-validation on the training data; it decides "
             "only at belief 1 or at the end")
    for d in docs:
        if d["rule"] == "belief":
            tau = d["belief_threshold"]
            # Thresholds close to 1 keep their digits: 0.9999999997 is not 1.000.
            how = f"belief >= {tau:.3f}" if tau < 0.999 else f"belief >= {tau:.10g}"
        else:
            how = {"end": "not decided before the end",
                   "floor": "no trained action is similar enough",
                   "withdrawn": _why_withdrawn(d)}.get(d["rule"], f"by {d['rule']}")
        last = d["trajectory"][-1]["label"] if d["trajectory"] else None
        # "Stable from" is only said of a guess that stayed on the answer to the end.
        stable = (f"stable from frame {d['stable_from_frame']}" if last == d["label"]
                  else f"the running guess ended on {last}" if last else "no event column")
        print(
            f"{_named(d)}: {d['label']} at frame {d['decision_frame']} (event column "
            f"{d['decision_column']}, {how}{why[d['file']]}); prediction power "
            f"{d['prediction_power']:.1f}%; {stable}"
        )
    return 2 if failed else 0


def _why_withdrawn(d: dict[str, Any]) -> str:
    """Why an early decision was withdrawn, as the rule has it (``withdrawn_at_end``): the
    whole chain's most similar class is another one below its floor, or the decided class
    ends more than the margin below its own floor (``d``: a prediction's ``to_dict()``)."""
    early = str(d["withdrawn"])
    ends, floors = d.get("end_scores") or {}, d.get("floors") or {}
    head = f"decided {early} early, withdrawn at the end: "
    if not ends or early not in ends or early not in floors:
        return head + "the whole chain does not support it"
    best = max(ends, key=lambda c: ends[c])
    if best != early and ends[best] < floors[best]:
        return head + "the whole chain is like no trained action"  # the numbers follow
    return head + (f"{early} is {ends[early]:.1f}% similar to the whole chain, far below its "
                   f"floor {floors[early]:.1f}%")


def _why_unknown(p: Prediction, floors: dict[str, float] | None) -> str:
    """For an "unknown" answer, the most alike trained class, its whole-chain similarity
    and the floor it missed (both percent), so that a user sees how far off it was."""
    if p.label != "unknown" or not p.end_scores or not floors:
        return ""
    best, score = max(p.end_scores.items(), key=lambda kv: kv[1])
    return f": most alike {best}, {score:.1f}% similar against its floor {floors[best]:.1f}%"


def _evaluate_takes(dataset: str | None, train: str | None, test: str | None,
                    library: bool, library_dir: str | None, ground_truth: str | None,
                    tuning: Tuning, workers: int | None, as_json: bool,
                    source: Source, rule: str, target_precision: float,
                    alignment: str) -> int:
    """A folder of takes: the episodes of every take, their accuracy and prediction power
    per true class; without a model, leave-one-take-out on the takes' ground truth."""
    from esec.episodes import evaluation_from_results, results_from_takes
    from esec.fileio import Progress
    from esec.readers.kit import read_kit_ground_truth

    if source.fmt != "kit-bimanual":
        raise ParameterError("evaluate --from: takes are evaluated for kit-bimanual only")
    if not dataset:
        raise ParameterError("evaluate --from kit-bimanual: expected a folder of takes")
    if not ground_truth:
        raise ParameterError("evaluate --from kit-bimanual: expected --ground-truth DIR")
    if test:
        raise ParameterError("evaluate --from kit-bimanual: --test is not used (give TAKES)")
    params = tuning.params()
    root = Path(dataset)
    folders = take_folders(root, source.fmt)
    takes = []
    with terminal_progress():
        bar = Progress(len(folders), "reading takes")
        for folder in folders:
            take = source.take(folder, params)
            truth = read_kit_ground_truth(ground_truth_path(ground_truth, folder, root))
            takes.append((take, truth))
            bar.advance()
        report_repairs([t for t, _ in takes])
        loto = not train and not library and not library_dir
        model = None if loto else chain_model(
            False, "none", params,
            training_samples(train, library, library_dir, params, workers), rule=rule,
            target_precision=target_precision, alignment=alignment)
        results = results_from_takes(takes, model, params=params,
                                     exclude_other_hand=source.exclude_other_hand,
                                     rule=rule, alignment=alignment,
                                     target_precision=target_precision)
    ev = evaluation_from_results(results)
    setup = ("leave-one-take-out (trained on the other takes' ground-truth episodes)" if loto
             else "trained on " + " and ".join(
                 ([f"--train {train}"] if train else [])
                 + (["the theoretical library"] if library else [])
                 + ([f"--library-dir {library_dir}"] if library_dir else [])))
    setup += f"; rule {rule}, alignment {alignment}"
    doc: dict[str, Any] = {"takes": len(folders), "setup": setup, **ev.to_dict(),
                           "recordings": [r.to_test_dict() for r in results]}
    if as_json:
        emit_json(doc, fractions=True)
    else:
        print(f"{len(folders)} take(s), {len(results)} detected episode(s); {setup}")
        print(ev.to_text())
    return 0


@click.command("evaluate",
               short_help="cross-validate recognition and prediction on a data set")
@click.argument("dataset", required=False, metavar="DATASET")
@click.option("--train", metavar="DIR", help="training data set folder (with --test)")
@click.option("--test", metavar="DIR", help="test data set folder (with --train)")
@click.option("--cv", type=click.IntRange(min=1), default=20, metavar="N",
              help="repetitions (default 20)")
@click.option("--train-fraction", type=float, default=2 / 3, metavar="F",
              help="share of each class used for training (default 2/3)")
@click.option("--seed", type=int, default=0, help="seed of the random splits")
@click.option("--method", default="esec", metavar="LIST",
              help="comma-separated methods: esec, sec, hmm")
@click.option("--denoise", default="none", metavar="LIST",
              help="comma-separated: none, greedy, viterbi (for esec and sec)")
@tuning_options()
@workers_option
@click.option("--report", metavar="FILE.md",
              help="write a markdown report, its plots beside it (FILE-*.png); its folder "
              "must exist")
@click.option("--ground-truth", metavar="DIR",
              help="with --from kit-bimanual: the ground-truth folder of the takes")
@click.option("--library", is_flag=True,
              help="with --from kit-bimanual: classify against the packaged library "
              "(without --train, --library or --library-dir: leave-one-take-out)")
@click.option("--library-dir", metavar="DIR",
              help="with --from kit-bimanual: classify against a folder of .esec chains")
@click.option("--plot", metavar="FILE",
              help="the earliness/accuracy curve of the calibrated rule (.png, .pdf, .svg); "
              "its folder must exist")
@rule_options
@source_options(hand=False)
@json_option()
@strict_option
def evaluate(dataset: str | None, train: str | None, test: str | None, cv: int,
             train_fraction: float, seed: int, method: str, denoise: str, tuning: Tuning,
             workers: int | None, report: str | None, ground_truth: str | None,
             library: bool, library_dir: str | None, plot: str | None, rule: str,
             target_precision: float, alignment: str, source: Source, as_json: bool,
             strict: bool) -> int:
    """Monte Carlo cross-validation on DATASET (one sub-folder per class), or --train DIR
    --test DIR. Reports accuracy, share predicted correctly and the frame-based prediction
    power P_F (thesis eq. 7) per class and, under the calibrated rule (default), the
    earliness/accuracy curve over belief thresholds with the fitted operating point
    (--plot FILE draws it). With --from kit-bimanual, DATASET is a folder of takes
    evaluated episode by episode against --ground-truth. JSON: every share
    is a fraction; "recordings" lists each test recording's result."""
    import esec.baselines  # noqa: F401  (registers the "hmm" method)

    graphs = source.fmt == "maniac-graph"
    if source.fmt and not graphs:
        for name, opt in (("cv", "--cv"), ("train_fraction", "--train-fraction"),
                          ("seed", "--seed"), ("method", "--method"), ("denoise", "--denoise"),
                          ("report", "--report"), ("plot", "--plot")):
            fail_unless_applies(given(name), opt, False, "without --from")
        fail_unless_applies(given("target_precision"), "--target-precision",
                            rule == "calibrated", "with --rule calibrated")
        return _evaluate_takes(dataset, train, test, library, library_dir, ground_truth,
                               tuning, workers, as_json, source, rule, target_precision,
                               alignment)
    for name, opt in (("ground_truth", "--ground-truth"), ("library", "--library"),
                      ("library_dir", "--library-dir")):
        fail_unless_applies(given(name), opt, False, "with --from kit-bimanual")
    refuse_reader_options(source, include_hand=False)
    refuse_for_graphs(source)
    refuse_for_chain_folders([dataset, train, test], tuning)
    from esec.learn.evaluate import evaluate_methods
    from esec.learn.evaluation_json import json_from_evaluations
    from esec.learn.samples import samples_from_dataset
    from esec.learn.splits import monte_carlo_splits

    def load(folder: str) -> list[Any]:
        if graphs:  # MANIAC key-frame graphs: <ACTION>_SECs/ folders at any depth
            return graph_samples(folder, params)
        if chains(folder):  # their chains, as esec convert --from maniac-graph wrote them
            from esec.keyframes import samples_from_chain_folder

            return samples_from_chain_folder(folder)
        return samples_from_dataset(folder, params, workers)

    def chains(folder: str) -> bool:
        from esec.keyframes import is_chain_folder

        return is_chain_folder(folder)
    from esec.report.evaluation import curve_table, plot_curve, summary_table, write_report

    params = tuning.params()
    from esec.denoise import DENOISERS
    from esec.learn.registry import METHODS

    methods = split_list(method, "--method", sorted(METHODS))
    denoisers = split_list(denoise, "--denoise", DENOISERS)
    if report:
        output_file(report, "--report")
    if plot:
        output_file(plot_path(plot, "--plot"), "--plot")
        if rule != "calibrated":
            raise ParameterError("--plot: the earliness/accuracy curve needs --rule calibrated")
    fail_unless_applies(given("target_precision"), "--target-precision", rule == "calibrated",
                        "with --rule calibrated")
    if dataset and (train or test):
        raise ParameterError("give either DATASET (cross-validation) or --train and --test")
    setup: dict[str, Any]
    with terminal_progress():
        if dataset:
            if not graphs and not chains(dataset):
                check_dataset(dataset, strict)
            samples = load(dataset)
            splits = monte_carlo_splits([s.label for s in samples], cv, train_fraction, seed)
            setup = {"dataset": dataset, "cv": cv, "train_fraction": train_fraction,
                     "seed": seed}
        elif train and test:
            import numpy as np

            fail_unless_applies(given("cv"), "--cv", False, "with DATASET")
            fail_unless_applies(given("train_fraction"), "--train-fraction", False,
                                "with DATASET")
            fail_unless_applies(given("seed"), "--seed", False, "with DATASET")
            if not graphs:
                for folder in (train, test):
                    if not chains(folder):
                        check_dataset(folder, strict)
            tr = load(train)
            te = load(test)
            unseen = sorted({s.label for s in te} - {s.label for s in tr})
            if unseen:
                # They count in the accuracy like every test recording: say so, or the
                # figure reads as if every class had been trained.
                warn(f"{test}: test class(es) {', '.join(unseen)} not in the training data "
                     f"{train}: they can only be named wrong or \"unknown\"")
            samples = tr + te
            splits = [(np.arange(len(tr)), np.arange(len(tr), len(samples)))]
            setup = {"train": train, "test": test}
        else:
            raise ParameterError(
                "expected a DATASET folder, or both --train DIR and --test DIR"
            )
        if not samples:
            raise DatasetError("no recordings to evaluate")
        classes = sorted({s.label for s in samples})
        if len(classes) < 2:
            # A one-class "classifier" is always right: its figures measure nothing.
            warn(f"{dataset or train}: one class only ({', '.join(classes)}): every answer "
                 "is that class, so accuracy and prediction power say nothing about "
                 "recognition")
        setup.update(params_setup(tuning.profile, params))
        converted = any(f is not None and chains(f) for f in (dataset, train, test))
        if graphs or converted:
            from esec.params import default_params

            # No profile applies to key frames (nor to chains converted from them): record
            # only the --param overrides.
            base = default_params()
            setup["profile"] = None
            setup["parameters"] = {k: v for k, v in setup["parameters"].items()
                                   if getattr(base, k) != v}
            setup["from"] = "maniac-graph" if graphs else "converted chains"
        setup.update({"rule": rule, "target_precision": target_precision,
                      "alignment": alignment})
        evaluations = evaluate_methods(samples, splits, methods, denoisers, params,
                                       rule=rule, target_precision=target_precision,
                                       alignment=alignment)
        doc = {**json_from_evaluations(evaluations), "setup": setup}
        if graphs:  # the thesis' MANIAC figures beside ours (esec.report.maniac)
            from esec.report.maniac import THESIS_MANIAC_KEY, beside_thesis_maniac

            doc[THESIS_MANIAC_KEY] = beside_thesis_maniac(doc["methods"])
        if plot and not curve_table(doc):
            raise ParameterError("--plot: no method has an earliness/accuracy curve "
                                 "(the calibrated rule applies to esec and sec)")
        from esec.fileio import all_or_nothing

        with all_or_nothing():  # the report, its figures and the plot, or none of them
            if report:
                write_report(Path(report), doc, samples)
            if plot:
                plot_curve(doc, plot)
    if as_json:
        emit_json(doc, fractions=True)
    else:
        curve = curve_table(doc)
        if curve:  # before the summary, whose last lines scripts read (MANIAC figures)
            print(curve + "\n")
        print(summary_table(doc))
        if report:
            print(f"\nreport: {report}")
        if plot:
            print(f"plot: {plot}")
    return 0


def register(group: click.Group) -> None:
    group.add_command(classify)
    group.add_command(predict)
    group.add_command(evaluate)
