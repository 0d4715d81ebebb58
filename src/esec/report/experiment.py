"""The recognition and prediction experiments as one run: simulate VR-style cube scenes,
extract their chains, evaluate ESEC, SEC and the HMM with and without grammar denoising,
measure the denoiser's detection and correction rates against the noise-free scenes, and
write a markdown report with plots (:mod:`esec.report.evaluation`).

``esec demo`` runs a small version (a few recordings per class, quick cross-validation);
``esec experiment`` the full one that produced ``docs/experiments/``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from esec import thesis
from esec.fileio import atomic_write_text
from esec.learn.chain_method import library_grammar
from esec.learn.evaluate import evaluate, evaluate_methods
from esec.learn.evaluation_json import json_from_evaluation, json_from_evaluations
from esec.learn.noise import NoiseRates, rates_by_class, total_rates
from esec.learn.registry import method_factory
from esec.learn.samples import Sample, samples_from_dataset
from esec.learn.splits import monte_carlo_splits
from esec.params import DEFAULT_PROFILE, Params, changed_parameters
from esec.report.evaluation import summary_table, write_report
from esec.sim import simulate_dataset

__all__ = ["ExperimentConfig", "run_experiment"]


@dataclass(frozen=True)
class ExperimentConfig:
    out: Path
    per_class: int = 30
    noise_levels: tuple[str, ...] = ("low", "high")
    cv: int = 20
    seed: int = 0
    methods: tuple[str, ...] = ("esec", "sec", "hmm")
    denoisers: tuple[str, ...] = ("none", "greedy", "viterbi")
    workers: int | None = None
    params: Params = field(default_factory=Params)
    #: The name of the profile ``params`` came from (recorded in every report's setup).
    profile: str = DEFAULT_PROFILE


def _noise_table(rates: dict[str, dict[str, NoiseRates]]) -> list[str]:
    out = ["| noise | denoiser | events | false events | detected | corrected (of detected) "
           "| false alarms (flagged cells in true events) | cell-frames unlike clean: before "
           "→ after |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for level, by in rates.items():
        for m, r in by.items():
            det = "–" if r.detection_rate is None else f"{100 * r.detection_rate:.1f}%"
            cor = "–" if r.correction_rate is None else f"{100 * r.correction_rate:.1f}%"
            out.append(f"| {level} | {m} | {r.events} | {r.false_events} | {det} | {cor} | "
                       f"{r.false_alarms} | {r.wrong_frames_before} → {r.wrong_frames_after} |")
    t2 = thesis.TABLE_2
    out.append(f"| thesis (MANIAC, Table 2) | greedy | – | {t2.false_events} | "
               f"{t2.detection_rate:.2f}% | {t2.correction_rate:.2f}% | "
               f"0 (FPR {t2.false_positive_rate:g}%) | – |")
    out.append("")
    for level, by in rates.items():
        for m, r in by.items():
            before, after = r.wrong_frames_before, r.wrong_frames_after
            verdict = ("closer to" if after < before else
                       "as far from" if after == before else "further from")
            out.append(f"- noise {level}, {m}: the denoised chains are {verdict} the clean ones "
                       f"({before} → {after} differing cell-frames).")
    out.append("- Why far fewer false events are detected than in the thesis: most false "
               "events of the simulated noise are a relation moved across a threshold for "
               "a whole event, whose row transitions the ideal chains make too, so no row "
               "grammar sees them (docs/spec-notes.md, \"Why most false events are not "
               "corrected\"); a false event counts as corrected only when its whole "
               "30-symbol column becomes a true column. This table uses the grammar of the "
               "35 ideal chains alone; docs/experiments/grammar-denoising.md gives the "
               "grammar learned from the training chains.")
    return out


#: Prediction rules compared (min candidates, margin): the thesis' rule first.
RULES: tuple[tuple[int, float], ...] = ((1, 0.0), (2, 2.0), (2, 5.0))


def _rule_sweep(samples: Sequence[Sample], cfg: ExperimentConfig) -> list[str]:
    """ESEC prediction under stricter decision rules: how right against how early."""
    splits = monte_carlo_splits([s.label for s in samples], cfg.cv, 2 / 3, cfg.seed)
    rows = ["| min candidates | margin (points) | accuracy | predicted correctly | "
            "P_F mean | P_F median |", "| --- | --- | --- | --- | --- | --- |"]
    for k, margin in RULES:
        params = cfg.params.with_(prediction_min_candidates=k, prediction_margin=margin)
        ev = json_from_evaluation(evaluate(samples, method_factory("esec", "none", params),
                                           splits))
        rows.append(
            f"| {k} | {margin:g} | {100 * ev['accuracy']:.1f}% | "
            f"{100 * ev['predicted_correctly']:.1f}% | "
            f"{ev['prediction_power_mean'] or 0:.1f}% | {ev['prediction_power_median'] or 0:.1f}% |"
        )
    return rows


def _maniac(method: str) -> str:
    pf, share = thesis.PREDICTION["MANIAC"][method]
    return f"{pf:.2f}% of {share:.1f}%"


def _kit(method: str) -> str:
    pf, share = thesis.PREDICTION["KIT"][method]
    return f"{pf:.2f}% of {share:.2f}%"


def _comparison(level: str, doc: dict[str, Any]) -> list[str]:
    """Sentences on where the three methods differ from the thesis (§5.4.2, Fig. 10) and
    why, filled with this run's numbers."""
    m = doc["methods"]

    def pf(name: str) -> float:
        return float(m[name]["prediction_power_mean"] or 0.0) if name in m else float("nan")

    def ok(name: str) -> float:
        return 100.0 * float(m[name]["predicted_correctly"] or 0.0) if name in m else float("nan")

    lines = [f"### noise {level}", ""]
    lines.append(
        f"- ESEC against SEC: P_F {pf('esec'):.1f}% vs {pf('sec'):.1f}% with {ok('esec'):.1f}% "
        f"vs {ok('sec'):.1f}% predicted correctly (thesis MANIAC {_maniac('esec')} vs "
        f"{_maniac('sec')}). ESEC predicts {'earlier' if pf('esec') > pf('sec') else 'later'} and "
        f"{'more' if ok('esec') > ok('sec') else 'less'} often right than the SEC (the "
        "thesis: earlier and more often right); the SEC cannot tell apart the hand-only "
        "actions whose touch rows are the same (push, lay: one touch and one release), "
        "which is why its push accuracy collapses."
    )
    if "hmm" in m:
        lines.append(
            f"- HMM: P_F {pf('hmm'):.1f}% with {ok('hmm'):.1f}% predicted correctly (thesis "
            f"MANIAC {_maniac('hmm')}, KIT {_kit('hmm')}). Against ESEC here it predicts "
            f"{'earlier' if pf('hmm') > pf('esec') else 'later'} (the thesis: later); the "
            "simulator draws every action's hand motion from one shared pool of "
            "primitives with the same ranges (reach, grasp, carry, loops, retreat: "
            "`esec.sim.primitives`), so what the trajectory still tells is what the object "
            "does with the hand (a shake oscillates in the air, a push stays on the table); "
            "across simulator styles the HMM falls far below ESEC "
            "(`docs/experiments/cross-domain.md`). Its 'predicted correctly' equals its "
            "accuracy because its last window is the whole recording (Appendix B)."
        )
    lines.append(
        f"- ESEC's P_F ({pf('esec'):.1f}%) is below the thesis' VR figure (Table 5.1: "
        f"{thesis.TABLE_5_1_TOTAL[0]:.2f}% mean) and MANIAC figure: the simulated hand spends "
        "a long, uneventful approach and "
        "retreat inside the scene (both count in L of eq. 7), and the deciding column of "
        "several actions (put on top, shake, push) comes late in the library itself "
        "(`esec tree`)."
    )
    lines.append("")
    return lines


def _evaluate_all(samples: Sequence[Sample], cfg: ExperimentConfig) -> dict[str, Any]:
    splits = monte_carlo_splits([s.label for s in samples], cfg.cv, 2 / 3, cfg.seed)
    return json_from_evaluations(
        evaluate_methods(samples, splits, cfg.methods, cfg.denoisers, cfg.params)
    )


def run_experiment(cfg: ExperimentConfig) -> tuple[Path, str]:
    """Run everything; returns the report's path and the text summary."""
    out = Path(cfg.out)
    data = out / "data"
    simulate_dataset(data / "none", cfg.per_class, cfg.seed, "none")
    clean = samples_from_dataset(data / "none", cfg.params, cfg.workers)
    sections: list[str] = []
    summaries: list[str] = []
    sweeps: list[str] = []
    comparisons: list[str] = []
    rates: dict[str, dict[str, NoiseRates]] = {}
    for level in cfg.noise_levels:
        if level != "none":
            simulate_dataset(data / level, cfg.per_class, cfg.seed, level)
        samples = (clean if level == "none"
                   else samples_from_dataset(data / level, cfg.params, cfg.workers))
        doc = _evaluate_all(samples, cfg)
        doc["setup"] = {"data": f"simulated, noise {level}", "per_class": cfg.per_class,
                        "cv": cfg.cv, "train_fraction": "2/3", "seed": cfg.seed,
                        "profile": cfg.profile,
                        "parameters": changed_parameters(cfg.params)}
        report = out / f"noise-{level}.md"
        write_report(report, doc, samples)
        summaries.append(f"noise {level}:\n{summary_table(doc)}")
        sections.append(f"- [noise {level}]({report.name})")
        comparisons.extend(_comparison(level, doc))
        sweeps.append(f"### noise {level}")
        sweeps.append("")
        sweeps.extend(_rule_sweep(samples, cfg))
        sweeps.append("")
        if level != "none":
            by: dict[str, NoiseRates] = {}
            for m in ("greedy", "viterbi"):
                by[m] = total_rates(list(rates_by_class(
                    samples, clean, m, library_grammar(), cfg.params).values()))
            rates[level] = by
    index = out / "README.md"
    # The learned grammar's page is written by `esec noise`; link it only where it exists.
    learned = (["- [grammar denoising with the grammar learned from the training folds]"
                "(grammar-denoising.md) (`esec noise`)"]
               if (out / "grammar-denoising.md").is_file()
               else ["- grammar denoising with the grammar learned from the training folds: "
                     "`esec noise` (not run for this report)"])
    lines = ["# Experiments on simulated VR cube scenes", "",
             f"{cfg.per_class} recordings per class of the ten chapter-5 actions, Monte Carlo "
             f"cross-validation with {cfg.cv} repetitions (2/3 of each class trains), seed "
             f"{cfg.seed}, extraction profile `{cfg.profile}`. Generated by `esec experiment "
             f"--out {out} --per-class {cfg.per_class} --cv {cfg.cv} --noise "
             f"{','.join(cfg.noise_levels)}`.", "",
             "## Reports", "", *sections, *learned, "",
             "## Where and why the methods differ from the thesis (§5.4.2, Fig. 10)", "",
             *comparisons,
             "## Grammar denoising against the noise-free scenes (cf. thesis Table 2)", "",
             "With the grammar of the 35 ideal chains alone and this run's parameters "
             f"(`denoise_margin = {cfg.params.denoise_margin:g}`); the grammar learned from "
             "data is measured by `esec noise`.", "",
             *_noise_table(rates), "",
             "## How early against how right: the prediction rule (ESEC, no denoising)", "",
             "The thesis' rule (1 candidate, margin 0) decides as soon as the identical "
             "prefixes share one class or the prefix similarity has any lead. Stricter rules "
             "(`--param prediction_min_candidates=K --param prediction_margin=M`) wait for "
             "more evidence (`docs/spec-notes.md`, \"Prediction rule\").", "",
             *sweeps,
             "## Summaries", "", "```", *summaries, "```", ""]
    atomic_write_text(index, "\n".join(lines))
    return index, "\n\n".join(summaries)
