"""``esec episodes TAKE_DIR [--ground-truth FILE] [--train DIR | --library] [--json]``: the
manipulations of each hand of a long take, each with its chain's class and online
prediction; and the episode evaluation behind ``esec evaluate --from kit-bimanual``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from esec.cli.convert import add_source_options, ground_truth_path, take_folders, take_from_args
from esec.cli.options import add_param_options, params_from_args
from esec.episodes import (
    EpisodeResult,
    analyse_episodes,
    evaluation_from_results,
    results_from_takes,
)
from esec.errors import ParameterError
from esec.fileio import Progress
from esec.learn.chain_method import ChainMethod
from esec.learn.registry import chain_method
from esec.learn.samples import Sample, library_samples, samples_from_dataset
from esec.params import Params
from esec.readers.kit import TruthSegment, read_kit_ground_truth

__all__ = ["model_from_args", "register", "run", "run_evaluate_takes", "text_from_result"]


def model_from_args(args: argparse.Namespace, params: Params) -> ChainMethod:
    """Nearest-chain model on ``--train DIR`` and/or ``--library`` (the theoretical library
    when neither is given)."""
    train: list[Sample] = []
    if getattr(args, "train", None):
        train.extend(samples_from_dataset(args.train, params, getattr(args, "workers", None)))
    if getattr(args, "library", False) or not train:
        train.extend(library_samples())
    sec = bool(getattr(args, "sec", False))
    return chain_method("sec" if sec else "esec", getattr(args, "denoise", "none"), params).fit(
        train
    )


def text_from_result(r: EpisodeResult) -> str:
    true = "" if r.true_label is None else f" [true: {r.true_label}]"
    model = "" if r.raw_label == r.label else f" (nearest {r.raw_label})"
    return (
        f"{r.hand} frames {r.start_frame}-{r.end_frame} (touch {r.touch_frame}, release "
        f"{r.release_frame}; {', '.join(r.objects)}): {r.label}{model}{true}; predicted "
        f"{r.predicted_label} at frame {r.decision_frame}, P_F {r.prediction_power:.1f}%"
    )


def _truth(args: argparse.Namespace) -> dict[str, tuple[TruthSegment, ...]] | None:
    if not args.ground_truth:
        return None
    return read_kit_ground_truth(args.ground_truth)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    fmt = args.source_format or "kit-bimanual"
    args.source_format = fmt
    if args.ground_truth and fmt != "kit-bimanual":
        raise ParameterError("--ground-truth is read for --from kit-bimanual only")
    take = take_from_args(args.take, args, params)
    truth = _truth(args)
    model = model_from_args(args, params)
    results = analyse_episodes(
        take, model, truth=truth, params=params, exclude_other_hand=args.exclude_other_hand
    )
    if args.json:
        if take.ground is not None:
            print(f"esec: {take.source}: ground {take.ground.how}", file=sys.stderr)
        print(json.dumps([r.to_json() for r in results]))
        return 0
    print(take.describe())
    if not take.hands and results:
        print(f"hand inferred from the whole take (thesis Table 1): {results[0].hand}")
    print(f"{len(results)} episode(s):")
    for r in results:
        print(text_from_result(r))
    if truth is not None:
        print()
        print(evaluation_from_results(results).to_text())
    return 0


def run_evaluate_takes(args: argparse.Namespace) -> int:
    """``esec evaluate TAKES --from kit-bimanual --ground-truth DIR [--train DIR |
    --library]``: the episodes of every take, their accuracy and prediction power per true
    class; without a model, leave-one-take-out on the takes' ground-truth episodes."""
    if args.source_format != "kit-bimanual":
        raise ParameterError("evaluate --from: takes are evaluated for kit-bimanual only")
    if not args.dataset:
        raise ParameterError("evaluate --from kit-bimanual: expected a folder of takes")
    if not args.ground_truth:
        raise ParameterError("evaluate --from kit-bimanual: expected --ground-truth DIR")
    if args.test:
        raise ParameterError("evaluate --from kit-bimanual: --test is not used (give TAKES)")
    params = params_from_args(args)
    root = Path(args.dataset)
    folders = take_folders(root, args.source_format)
    takes = []
    bar = Progress(len(folders), "reading takes")
    try:
        for folder in folders:
            take = take_from_args(folder, args, params)
            truth = read_kit_ground_truth(ground_truth_path(args.ground_truth, folder, root))
            takes.append((take, truth))
            bar.advance()
    finally:
        bar.close()
    loto = not args.train and not args.library
    model = None if loto else model_from_args(args, params)
    results = results_from_takes(
        takes, model, params=params, exclude_other_hand=args.exclude_other_hand,
        sec=bool(getattr(args, "sec", False)),
    )
    ev = evaluation_from_results(results)
    setup = ("leave-one-take-out (trained on the other takes' ground-truth episodes)" if loto
             else "trained on " + " and ".join(
                 ([f"--train {args.train}"] if args.train else [])
                 + (["the theoretical library"] if args.library else [])))
    doc: dict[str, Any] = {"takes": len(folders), "setup": setup, **ev.to_json()}
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"{len(folders)} take(s), {len(results)} detected episode(s); {setup}")
        print(ev.to_text())
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "episodes", help="per-hand episodes of a long take, each classified and predicted",
        description="Cut each hand's stream of a take into manipulations (first touch after "
        "idle to release and retreat), extract each one's ESEC with that hand as the Hand, "
        "classify it and predict it online. Without --train the theoretical library is used.",
    )
    p.add_argument("take", metavar="TAKE_DIR", help="a take folder (KIT: with 3d_objects/)")
    p.add_argument("--ground-truth", metavar="FILE", help="the take's ground-truth file")
    p.add_argument("--train", metavar="DIR", help="data set folder of labelled recordings "
                   "(e.g. from esec convert --episodes)")
    p.add_argument("--library", action="store_true",
                   help="train on the theoretical library (the default without --train)")
    p.add_argument("--sec", action="store_true", help="use the SEC (touch rows only)")
    add_param_options(p)
    p.add_argument("--json", action="store_true", help="print the episodes as JSON")
    add_source_options(p, hand=False)
    p.set_defaults(func=run, workers=None, denoise="none")
