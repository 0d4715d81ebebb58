"""``esec demo`` and ``esec experiment``: simulate, evaluate, report."""

from __future__ import annotations

import time
from typing import Any

import click

from esec.cli._common import Tuning, output_folder, terminal_progress, tuning_options
from esec.errors import ParameterError

__all__ = ["register"]


def _levels(text: str) -> tuple[str, ...]:
    levels = tuple(t.strip() for t in text.split(",") if t.strip())
    for lev in levels:
        if lev not in ("none", "low", "high"):
            raise ParameterError(f"--noise: expected none, low and/or high, got {lev!r}")
    if not levels:
        raise ParameterError("--noise: expected at least one level")
    return levels


#: The two commands differ only in their defaults: a quick demo, and the full run behind
#: docs/experiments.
_COMMANDS = (
    ("demo", "simulate a small data set, evaluate ESEC/SEC/HMM, write a report",
     "demo-out", 6, "low", 5, ("none", "greedy")),
    ("experiment", "the full simulated evaluation behind docs/experiments",
     "docs/experiments", 30, "low,high", 20, ("none", "greedy", "viterbi")),
)


def _command(name: str, help_text: str, out: str, per_class: int, noise: str, cv: int,
             denoisers: tuple[str, ...]) -> click.Command:
    @click.option("--out", default=out, metavar="DIR", show_default=True,
                  help="folder of the report, its figures and the simulated data (made if "
                  "missing; the folder above it must exist)")
    @click.option("--per-class", type=int, default=per_class, metavar="N", show_default=True,
                  help="simulated recordings per action")
    @click.option("--noise", default=noise, metavar="LEVELS", show_default=True,
                  help="comma-separated noise levels: none, low, high")
    @click.option("--cv", type=int, default=cv, metavar="N", show_default=True,
                  help="Monte Carlo repetitions")
    @click.option("--seed", type=int, default=0, show_default=True, help="random seed")
    @click.option("--workers", type=int, default=None, metavar="N",
                  help="processes for extraction (default: number of cores)")
    @tuning_options()
    def run(out: str, per_class: int, noise: str, cv: int, seed: int, workers: int | None,
            tuning: Tuning) -> int:
        # The evaluation (scikit-learn, SciPy, matplotlib) loads only when the command runs.
        from esec.report.experiment import ExperimentConfig, run_experiment

        start = time.monotonic()
        cfg = ExperimentConfig(output_folder(out, "--out"), per_class=per_class,
                               noise_levels=_levels(noise), cv=cv, seed=seed,
                               denoisers=denoisers, workers=workers,
                               params=tuning.params(), profile=tuning.profile)
        with terminal_progress():
            index, summary = run_experiment(cfg)
        print(summary)
        print(f"\nreport: {index}  ({time.monotonic() - start:.0f} s)")
        return 0

    run.__doc__ = (f"{help_text[0].upper()}{help_text[1:]}: simulate the thesis' VR cube "
                   "scenes with tracker noise, evaluate every method across noise levels "
                   "and write a Markdown report with figures to --out.")
    cmd: Any = click.command(name, short_help=help_text)(run)
    return cmd  # type: ignore[no-any-return]


def register(group: click.Group) -> None:
    for spec in _COMMANDS:
        group.add_command(_command(*spec))
