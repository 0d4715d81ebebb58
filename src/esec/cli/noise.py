"""``esec noise --clean DIR --noisy DIR``: how well grammar denoising detects and corrects
the errors of noisy chains whose clean chain is known (thesis §5.1, Table 2)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from esec.cli.options import add_param_options, params_from_args
from esec.errors import DatasetError, ParameterError
from esec.learn.evaluate import library_grammar
from esec.learn.noise import rates_by_class, total_rates
from esec.learn.samples import samples_from_paths
from esec.recording import dataset_paths

__all__ = ["register"]


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.2f}%"


def run(args: argparse.Namespace) -> int:
    methods = [m.strip() for m in args.denoise.split(",") if m.strip()]
    for m in methods:
        if m not in ("greedy", "viterbi"):
            raise ParameterError(f"--denoise: expected greedy and/or viterbi, got {m!r}")
    clean_root, noisy_root = Path(args.clean), Path(args.noisy)
    clean_paths = {p.relative_to(clean_root): p for p in dataset_paths(clean_root)}
    noisy_paths = {p.relative_to(noisy_root): p for p in dataset_paths(noisy_root)}
    common = sorted(set(clean_paths) & set(noisy_paths))
    if not common:
        raise DatasetError(f"{noisy_root}: no recording has a counterpart of the same "
                           f"relative path in {clean_root}")
    params = params_from_args(args)
    clean = samples_from_paths([clean_paths[k] for k in common], clean_root, params,
                               workers=args.workers or 1, label="extracting clean")
    noisy = samples_from_paths([noisy_paths[k] for k in common], noisy_root, params,
                               workers=args.workers or 1, label="extracting noisy")
    doc: dict[str, object] = {"recordings": len(common), "methods": {},
                              "grammar": "learned from the noisy chains, library as prior"}
    for m in methods:
        per_class = rates_by_class(noisy, clean, m, library_grammar(), params)
        total = total_rates(list(per_class.values()))
        doc["methods"][m] = {  # type: ignore[index]
            **total.to_json(),
            "per_class": {k: v.to_json() for k, v in per_class.items()},
        }
    if args.json:
        print(json.dumps(doc))
        return 0
    print(f"{len(common)} recording pairs; thesis Table 2: 749 false events, 52.75% detected, "
          "64.12% of those corrected, FPR 0%")
    for m, r in doc["methods"].items():  # type: ignore[attr-defined]
        print(f"\n{m}: {r['false_events']} false events of {r['events']}, "
              f"{_pct(r['detection_rate'])} detected, {_pct(r['correction_rate'])} of those "
              f"corrected; {r['false_alarms']} true events rejected; "
              f"cell-frames unlike the clean chain {r['wrong_frames_before']} -> "
              f"{r['wrong_frames_after']}")
        for k, v in r["per_class"].items():
            print(f"  {k:<12} false events {v['false_events']:>4}  detected "
                  f"{_pct(v['detection_rate']):>8}  corrected {_pct(v['correction_rate']):>8}")
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "noise", help="detection and correction rates of denoising (clean data known)",
        description="Pair each recording of --noisy with the recording of the same relative "
        "path in --clean (the same scene without noise) and measure how many errors of the "
        "noisy chain the grammar detects and corrects (thesis §5.1, Table 2).",
    )
    p.add_argument("--clean", required=True, metavar="DIR")
    p.add_argument("--noisy", required=True, metavar="DIR")
    p.add_argument("--denoise", default="greedy,viterbi", metavar="LIST")
    p.add_argument("--workers", type=int, default=None, metavar="N")
    p.add_argument("--json", action="store_true")
    add_param_options(p)
    p.set_defaults(func=run)
