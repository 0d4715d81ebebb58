"""``esec classify``, ``esec predict`` and ``esec evaluate``: recognition and prediction of
actions from recordings (thesis §4.9, §4.10, §5.3-5.4; chapter 5)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from esec.cli.options import add_param_options, params_from_args, terminal_progress
from esec.errors import DatasetError, ParameterError
from esec.learn.chain_method import ChainMethod
from esec.learn.evaluate import evaluate_methods
from esec.learn.evaluation_json import json_from_evaluations
from esec.learn.registry import chain_method
from esec.learn.samples import (
    Sample,
    library_samples,
    sample_from_recording,
    samples_from_dataset,
)
from esec.learn.splits import monte_carlo_splits
from esec.params import Params
from esec.recording import read_recording

__all__ = ["register"]


def _params(args: argparse.Namespace) -> Params:
    return params_from_args(args)


def _training(args: argparse.Namespace) -> list[Sample]:
    train: list[Sample] = []
    if args.train:
        train.extend(samples_from_dataset(args.train, _params(args), args.workers,
                                          terminal_progress(f"extracting {args.train}")))
    if args.library:
        train.extend(library_samples())
    if not train:
        raise ParameterError("expected training data: --train DIR, --library, or both")
    return train


def _query(path: str, params: Params, args: argparse.Namespace | None = None) -> Sample:
    if args is not None and getattr(args, "source_format", None):
        from dataclasses import replace as _replace

        from esec.cli.convert import recording_from_args

        # A take folder (issue 8). A query's label is never used; "?" is not a valid label.
        rec = _replace(recording_from_args(path, args, params)[1], label="unlabelled")
    else:
        rec = read_recording(path)
    if rec.label is None:
        from dataclasses import replace

        rec = replace(rec, label="unlabelled")
    return sample_from_recording(rec, params)


def _model(args: argparse.Namespace) -> ChainMethod:
    return chain_method("sec" if args.sec else "esec", args.denoise, _params(args)).fit(
        _training(args)
    )


def run_classify(args: argparse.Namespace) -> int:
    model = _model(args)
    out: list[dict[str, Any]] = []
    for path in args.recordings:
        result = model.classification(_query(path, _params(args), args))
        out.append({
            "file": path,
            "label": result.label,
            "similarity": round(result.similarity, 4),
            "scores": {k: round(v, 4) for k, v in result.scores.items()},
        })
    if args.json:
        print(json.dumps(out))
    else:
        for row in out:
            print(f"{row['file']}: {row['label']} ({row['similarity']:.1f}% similar)")
    return 0


def run_predict(args: argparse.Namespace) -> int:
    model = _model(args)
    s = _query(args.recording, _params(args), args)
    p = model.predict_early(s)
    doc = {
        "file": args.recording,
        "label": p.label,
        "decision_frame": p.decision_frame,
        "decision_column": p.decision_column,
        "prediction_power": round(p.prediction_power, 4),
        "event_prediction_power": round(p.event_prediction_power, 4),
        "stable_from_frame": p.stable_from_frame,
        "rule": p.rule,
        "first_frame": s.first,
        "last_frame": s.last,
    }
    if args.json:
        print(json.dumps(doc))
    else:
        print(
            f"{args.recording}: {p.label} at frame {p.decision_frame} (event column "
            f"{p.decision_column}, by {p.rule}); prediction power "
            f"{p.prediction_power:.1f}%; stable from frame {p.stable_from_frame}"
        )
    return 0


def _split_list(text: str, what: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise ParameterError(f"{what}: expected a comma-separated list, got {text!r}")
    return items


def run_evaluate(args: argparse.Namespace) -> int:
    from esec.report.evaluation import summary_table, write_report

    if getattr(args, "source_format", None):
        from esec.cli.episodes import run_evaluate_takes

        return run_evaluate_takes(args)  # a folder of takes, per-hand episodes (issue 8)
    params = _params(args)
    methods = _split_list(args.method, "--method")
    denoisers = _split_list(args.denoise, "--denoise")
    if args.dataset and (args.train or args.test):
        raise ParameterError("give either DATASET (cross-validation) or --train and --test")
    if args.dataset:
        samples = samples_from_dataset(args.dataset, params, args.workers,
                                       terminal_progress(f"extracting {args.dataset}"))
        splits = monte_carlo_splits(
            [s.label for s in samples], args.cv, args.train_fraction, args.seed
        )
        setup = {"dataset": args.dataset, "cv": args.cv, "train_fraction": args.train_fraction,
                 "seed": args.seed}
    elif args.train and args.test:
        import numpy as np

        train = samples_from_dataset(args.train, params, args.workers,
                                     terminal_progress(f"extracting {args.train}"))
        test = samples_from_dataset(args.test, params, args.workers,
                                    terminal_progress(f"extracting {args.test}"))
        samples = train + test
        splits = [(np.arange(len(train)), np.arange(len(train), len(samples)))]
        setup = {"train": args.train, "test": args.test}
    else:
        raise ParameterError("expected a DATASET folder, or both --train DIR and --test DIR")
    if not samples:
        raise DatasetError("no recordings to evaluate")
    evaluations = evaluate_methods(samples, splits, methods, denoisers, params,
                                   terminal_progress("evaluating"))
    doc = {**json_from_evaluations(evaluations), "setup": setup}
    if args.report:
        write_report(Path(args.report), doc, samples)
    if args.json:
        print(json.dumps(doc))
    else:
        print(summary_table(doc))
        if args.report:
            print(f"\nreport: {args.report}")
    return 0


def _common(p: argparse.ArgumentParser, train: bool = True) -> None:
    if train:
        p.add_argument("--train", metavar="DIR", help="data set folder of labelled recordings")
        p.add_argument("--library", action="store_true",
                       help="also train on the theoretical library's ideal chains")
    p.add_argument("--sec", action="store_true", help="use the SEC (touch rows only)")
    p.add_argument("--denoise", default="none", metavar="M",
                   help="grammar denoising: none, greedy (thesis) or viterbi")
    add_param_options(p)
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes for extraction (default: number of cores)")
    p.add_argument("--json", action="store_true", help="print JSON")
    from esec.cli.convert import add_source_options

    add_source_options(p)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("classify", help="classify recordings by their nearest chain")
    p.add_argument("recordings", nargs="+", metavar="RECORDING")
    _common(p)
    p.set_defaults(func=run_classify)

    p = subparsers.add_parser("predict", help="predict a recording's action online")
    p.add_argument("recording", metavar="RECORDING")
    _common(p)
    p.set_defaults(func=run_predict)

    p = subparsers.add_parser(
        "evaluate", help="cross-validate recognition and prediction on a data set",
        description="Monte Carlo cross-validation on DATASET (one sub-folder per class), "
        "or --train DIR --test DIR. Reports accuracy, share predicted correctly and the "
        "frame-based prediction power P_F (thesis eq. 7) per class.",
    )
    p.add_argument("dataset", nargs="?", metavar="DATASET")
    p.add_argument("--train", metavar="DIR")
    p.add_argument("--test", metavar="DIR")
    p.add_argument("--cv", type=int, default=20, metavar="N", help="repetitions (default 20)")
    p.add_argument("--train-fraction", type=float, default=2 / 3, metavar="F",
                   help="share of each class used for training (default 2/3)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random splits")
    p.add_argument("--method", default="esec", metavar="LIST",
                   help="comma-separated methods: esec, sec, hmm")
    p.add_argument("--denoise", default="none", metavar="LIST",
                   help="comma-separated: none, greedy, viterbi (for esec and sec)")
    add_param_options(p)
    p.add_argument("--workers", type=int, default=None, metavar="N")
    p.add_argument("--report", metavar="FILE.md", help="write a markdown report with plots")
    p.add_argument("--ground-truth", metavar="DIR",
                   help="with --from kit-bimanual: the ground-truth folder of the takes")
    p.add_argument("--library", action="store_true",
                   help="with --from kit-bimanual: classify against the theoretical library "
                   "(without --train or --library: leave-one-take-out)")
    from esec.cli.convert import add_source_options

    add_source_options(p, hand=False)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_evaluate)
