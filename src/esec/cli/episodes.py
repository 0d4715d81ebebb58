"""``esec episodes TAKE_DIR [--ground-truth FILE] [--train DIR | --library] [--json]``: the
manipulations of each hand of a long take, each with its chain's class and online
prediction."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

import click

from esec.cli._common import (
    Source,
    Tuning,
    chain_model,
    emit_json,
    fail_unless_applies,
    given,
    json_option,
    report_repairs,
    rule_options,
    source_options,
    terminal_progress,
    training_samples,
    tuning_options,
    warn,
)
from esec.errors import ParameterError

if TYPE_CHECKING:  # esec.episodes (and the learners under it) load when the command runs
    from esec.episodes import EpisodeResult

__all__ = ["register", "text_from_result"]


def text_from_result(r: EpisodeResult) -> str:
    true = "" if r.true_label is None else f" [true: {r.true_label}]"
    model = "" if r.raw_label == r.label else f" (nearest {r.raw_label})"
    return (
        f"{r.hand} frames {r.start_frame}-{r.end_frame} (touch {r.touch_frame}, release "
        f"{r.release_frame}; {', '.join(r.objects)}): {r.label}{model}{true}; predicted "
        f"{r.predicted_label} at frame {r.decision_frame}, P_F {r.prediction_power:.1f}%"
    )


@click.command("episodes",
               short_help="per-hand episodes of a long take, each classified and predicted")
@click.argument("take", metavar="TAKE_DIR")
@click.option("--ground-truth", metavar="FILE", help="the take's ground-truth file")
@click.option("--train", metavar="DIR", help="data set folder of labelled recordings "
              "(e.g. from esec convert --episodes)")
@click.option("--library", is_flag=True,
              help="train on the packaged library (the default without --train or "
              "--library-dir)")
@click.option("--library-dir", metavar="DIR", help="train on a folder of .esec chains")
@click.option("--sec", is_flag=True, help="use the SEC (touch rows only)")
@tuning_options()
@rule_options
@json_option("print the episodes as JSON")
@source_options(hand=False)
def episodes(take: str, ground_truth: str | None, train: str | None, library: bool,
             library_dir: str | None, sec: bool, tuning: Tuning, rule: str,
             target_precision: float, alignment: str, as_json: bool,
             source: Source) -> int:
    """Cut each hand's stream of a take into manipulations (first touch after idle to
    release and retreat), extract each one's ESEC with that hand as the Hand, classify it
    and predict it online. Without --train the theoretical library is used, and the
    prediction is the thesis' rule unless --rule is given: one ideal chain per class
    cannot calibrate a belief."""
    from esec.episodes import analyse_episodes, evaluation_from_results
    from esec.readers.kit import check_truth_fits, read_kit_ground_truth

    params = tuning.params()
    from dataclasses import replace

    if source.fmt is None:
        source = replace(source, fmt="kit-bimanual")
    if source.fmt == "maniac-graph":
        raise ParameterError("--from maniac-graph: a key-frame graph is one demonstration, "
                             "not a stream to cut into episodes; give it to extract, "
                             "classify or predict")
    if ground_truth and source.fmt != "kit-bimanual":
        raise ParameterError("--ground-truth is read for --from kit-bimanual only")
    with terminal_progress():
        the_take = source.take(take, params)
        truth = None if not ground_truth else read_kit_ground_truth(ground_truth)
        if truth is not None and ground_truth:
            late = check_truth_fits(truth, the_take.frame_numbers, ground_truth, take,
                                    the_take.recording.fps)
            if late:
                warn(late)
        use_library = library or not (train or library_dir)
        if not (train or library_dir) and not given("rule"):
            rule = "thesis"  # stated below; --rule calibrated with the library is an error
        fail_unless_applies(given("target_precision"), "--target-precision",
                            rule == "calibrated", "with --rule calibrated")
        model = chain_model(sec, "none", params,
                            training_samples(train, use_library, library_dir, params, None),
                            rule=rule, target_precision=target_precision,
                            alignment=alignment)
        results = analyse_episodes(the_take, model, truth=truth, params=params,
                                   exclude_other_hand=source.exclude_other_hand)
    if as_json:
        if the_take.ground is not None:
            print(f"esec: {the_take.source}: ground {the_take.ground.how}", file=sys.stderr)
        report_repairs([the_take])  # the text output lists them in describe()
        emit_json([r.to_dict() for r in results], fractions=True)
        return 0
    print(the_take.describe())
    if not the_take.hands and results:
        print(f"hand inferred from the whole take (thesis Table 1): {results[0].hand}")
    print(f"predicted by the {rule} rule"
          + (" (the library has one chain per class: too few to calibrate a belief; "
             "--train DIR for the calibrated rule)" if rule == "thesis" and not given("rule")
             else ""))
    print(f"{len(results)} episode(s):")
    for r in results:
        print(text_from_result(r))
    if truth is not None:
        print()
        print(evaluation_from_results(results).to_text())
    return 0


def register(group: click.Group) -> None:
    group.add_command(episodes)
