"""``esec noise --clean DIR --noisy DIR``: how well grammar denoising detects and corrects
the errors of noisy chains whose clean chain is known (thesis §5.1, Table 2)."""

from __future__ import annotations

from pathlib import Path

import click

from esec import thesis
from esec.cli._common import (
    Tuning,
    check_dataset,
    emit_json,
    json_option,
    strict_option,
    terminal_progress,
    tuning_options,
    workers_option,
)
from esec.errors import DatasetError, ParameterError
from esec.recording import dataset_paths

__all__ = ["register"]


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.2f}%"


@click.command("noise",
               short_help="detection and correction rates of denoising (clean data known)")
@click.option("--clean", required=True, metavar="DIR", help="the data set without noise")
@click.option("--noisy", required=True, metavar="DIR",
              help="the same scenes with noise (same relative paths)")
@click.option("--denoise", default="greedy,viterbi", metavar="LIST",
              help="comma-separated denoisers: greedy and/or viterbi")
@workers_option
@json_option()
@tuning_options()
@strict_option
def noise(clean: str, noisy: str, denoise: str, workers: int | None, as_json: bool,
          tuning: Tuning, strict: bool) -> int:
    """Pair each recording of --noisy with the recording of the same relative path in
    --clean (the same scene without noise) and measure how many errors of the noisy chain
    the grammar detects and corrects (thesis §5.1, Table 2). Each recording is denoised by
    the grammar learned from the noisy chains of the other folds (five, by position in the
    sorted list). Rates are fractions."""
    # The learners (and scikit-learn under them) load only when the command runs.
    from esec.learn.chain_method import library_grammar
    from esec.learn.noise import rates_by_class, total_rates
    from esec.learn.samples import samples_from_paths

    methods = [m.strip() for m in denoise.split(",") if m.strip()]
    for m in methods:
        if m not in ("greedy", "viterbi"):
            raise ParameterError(f"--denoise: expected greedy and/or viterbi, got {m!r}")
    clean_root, noisy_root = Path(clean), Path(noisy)
    clean_paths = {p.relative_to(clean_root): p for p in dataset_paths(clean_root)}
    noisy_paths = {p.relative_to(noisy_root): p for p in dataset_paths(noisy_root)}
    common = sorted(set(clean_paths) & set(noisy_paths))
    if not common:
        raise DatasetError(f"{noisy_root}: no recording has a counterpart of the same "
                           f"relative path in {clean_root}")
    params = tuning.params()
    with terminal_progress():
        check_dataset(clean, strict)
        check_dataset(noisy, strict)
        clean_s = samples_from_paths([clean_paths[k] for k in common], clean_root, params,
                                     workers=workers or 1, label="extracting clean")
        noisy_s = samples_from_paths([noisy_paths[k] for k in common], noisy_root, params,
                                     workers=workers or 1, label="extracting noisy")
    per_method: dict[str, dict[str, object]] = {}
    for m in methods:
        # The grammar: learned from the noisy chains of the other folds (no label, no clean
        # chain, not the chain itself) with the library's as prior.
        per_class = rates_by_class(noisy_s, clean_s, m, library_grammar(), params)  # type: ignore[arg-type]
        total = total_rates(list(per_class.values()))
        per_method[m] = {
            **total.to_dict(),
            "per_class": {k: v.to_dict() for k, v in per_class.items()},
        }
    doc: dict[str, object] = {"recordings": len(common), "methods": per_method}
    if as_json:
        emit_json(doc)
        return 0
    t2 = thesis.TABLE_2
    print(f"{len(common)} recording pairs; thesis Table 2: {t2.false_events} false events, "
          f"{t2.detection_rate:.2f}% detected, {t2.correction_rate:.2f}% of those corrected, "
          f"FPR {t2.false_positive_rate:g}%")
    for m, r in per_method.items():
        pc: dict[str, dict[str, object]] = r["per_class"]  # type: ignore[assignment]
        print(f"\n{m}: {r['false_events']} false events of {r['events']}, "
              f"{_pct(r['detection_rate'])} detected, "  # type: ignore[arg-type]
              f"{_pct(r['correction_rate'])} of those "  # type: ignore[arg-type]
              f"corrected; {r['false_alarms']} true events rejected; "
              f"cell-frames unlike the clean chain {r['wrong_frames_before']} -> "
              f"{r['wrong_frames_after']} ({r['frames_fixed']} fixed, "
              f"{r['frames_broken']} broken); of the false events {r['one_frame']} last one "
              f"frame, {r['one_cell']} are one cell from a true column")
        for k, v in pc.items():
            print(f"  {k:<12} false events {v['false_events']:>4}  detected "
                  f"{_pct(v['detection_rate']):>8}  "  # type: ignore[arg-type]
                  f"corrected {_pct(v['correction_rate']):>8}")  # type: ignore[arg-type]
    return 0


def register(group: click.Group) -> None:
    group.add_command(noise)
