"""The study report: markdown with the plots of thesis Figs. 5.7-5.14 (``--report DIR``)."""

from __future__ import annotations

import io
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from esec.errors import StudyError
from esec.fileio import atomic_write_bytes, atomic_write_text
from esec.report.evaluation import THESIS_TABLE_5_1
from esec.study.analysis import HISTOGRAM_BIN, StudyAnalysis
from esec.study.scenes import display_name

__all__ = ["write_study_report"]

REPORT_NAME = "study.md"


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())
    _pyplot().close(fig)


def _fmt(v: float | None, digits: int = 1) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _plot_speed_accuracy(a: StudyAnalysis, path: Path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for group, colour in ((a.participants, "tab:blue"), (a.removed, "tab:red")):
        xs = [100 * a.error_rates[p] for p in group if a.speed[p] is not None]
        ys = [a.speed[p] for p in group if a.speed[p] is not None]
        ax.scatter(xs, ys, c=colour, s=18, label="kept" if group is a.participants else "removed")
    ax.set_xlabel("wrong answers (%)")
    ax.set_ylabel("mean predictability (%)")
    ax.set_title("speed against accuracy (thesis Fig. 5.7)")
    ax.legend(fontsize=8)
    _save(fig, path)


def _plot_learning(a: StudyAnalysis, path: Path) -> None:
    def draw(ax: Any, key: str) -> None:
        pts = a.learning[key]
        ax.bar([q["trial"] for q in pts], [q["predictability_mean"] for q in pts],
               yerr=[q["predictability_std"] for q in pts], color="tab:blue", ecolor="grey",
               capsize=1)
        ax.set_ylim(0, 100)

    _panel_grid([*a.actions, "all"], path,
                "predictability by trial number (thesis Figs. 5.8, 5.9)", draw)


def _panel_grid(keys: list[str], path: Path, title: str,
                draw: Callable[[Any, str], None]) -> None:
    """One small panel per key (an action, or "all"), four to a row, ``draw(ax, key)``
    filling each."""
    plt = _pyplot()
    cols = 4
    rows = max(1, math.ceil(len(keys) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.4 * rows), squeeze=False)
    for ax, key in zip(axes.flat, keys, strict=False):
        draw(ax, key)
        ax.set_title("all actions" if key == "all" else display_name(key), fontsize=9)
    for ax in list(axes.flat)[len(keys):]:
        ax.axis("off")
    fig.suptitle(title)
    _save(fig, path)


def _plot_histograms(a: StudyAnalysis, path: Path) -> None:
    def draw(ax: Any, act: str) -> None:
        hist = a.histogram(act)
        ax.bar(list(hist), list(hist.values()), width=HISTOGRAM_BIN, align="edge",
               color="tab:green", edgecolor="black")
        ax.set_xlim(0, 100)

    _panel_grid(list(a.actions), path, "participants' median predictability, bins of 3 "
                     "(thesis Fig. 5.10)", draw)


def _plot_human_vs_esec(a: StudyAnalysis, path: Path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(6, 1.1 * len(a.actions)), 3.8))
    rng = np.random.default_rng(0)  # fixed jitter: the same report every run
    for i, act in enumerate(a.actions):
        vals = list(a.person_medians[act].values())
        ax.scatter(i + rng.uniform(-0.25, 0.25, len(vals)), vals, s=10, c="tab:blue")
        med = a.per_action[act]["predictability_median"]
        if med is not None:
            ax.hlines(med, i - 0.35, i + 0.35, colors="green", linewidth=2)
        if a.esec is not None and a.esec[act]["predictability_median"] is not None:
            ax.vlines(i + 0.4, 0, a.esec[act]["predictability_median"], colors="red", linewidth=3)
    ax.set_xticks(range(len(a.actions)), [display_name(x) for x in a.actions], rotation=30)
    ax.set_ylabel("predictability (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"participants' medians (dots), their median (green), ESEC's median (red); "
                 f"motor time {a.params.motor_time} s (thesis Figs. 5.12, 5.13)", fontsize=9)
    _save(fig, path)


def _plot_columns(a: StudyAnalysis, path: Path) -> None:
    def draw(ax: Any, act: str) -> None:
        hist = a.human_columns[act]
        ax.bar(list(hist), list(hist.values()), color="tab:purple")
        if a.columns_relative:
            ax.axvline(0, color="red", linewidth=1)

    what = "column − ESEC's decision column" if a.columns_relative else "ESEC column"
    _panel_grid(list(a.actions), path, "human decision, mapped onto the scene's ESEC: "
                     f"{what} (thesis Fig. 5.14)", draw)


def write_study_report(analysis: StudyAnalysis, folder: str | Path, source: str) -> Path:
    """Write ``folder/study.md`` and its plots; returns the markdown's path. ``source``
    names the data analysed (a database or a results folder) in the text."""
    root = Path(folder)
    if root.exists() and not root.is_dir():
        raise StudyError(str(root), 0, "expected a folder for the report, found a file")
    root.mkdir(parents=True, exist_ok=True)
    a = analysis
    plots = {
        "speed_accuracy.png": _plot_speed_accuracy,
        "learning.png": _plot_learning,
        "histograms.png": _plot_histograms,
        "human_vs_esec.png": _plot_human_vs_esec,
        "decision_columns.png": _plot_columns,
    }
    for name, plot in plots.items():
        plot(a, root / name)
    lines = [
        "# Human prediction study",
        "",
        f"Data: `{source}`. {len(a.participants)} participants kept"
        + (f", removed as low performers: {', '.join(a.removed)}" if a.removed else "")
        + f". Motor time subtracted: {a.params.motor_time} s. Removal rule: error rate above "
        f"Q3 + max({a.params.removal_iqr_factor} × IQR, {a.params.removal_min_excess}) of all "
        "participants' error rates.",
        "",
        "Predictability of a correct trial = 100 × (1 − max(0, time − motor) / duration); "
        "median = median over participants of each one's median.",
        "",
    ]
    head = "| action | trials | accuracy | mean | median |"
    rule = "| --- | ---: | ---: | ---: | ---: |"
    if a.esec is not None:
        head += " ESEC accuracy | ESEC mean | ESEC median | thesis ESEC mean | thesis ESEC median |"
        rule += " ---: | ---: | ---: | ---: | ---: |"
    lines += [head, rule]
    for act in a.actions:
        r = a.per_action[act]
        acc = None if r["accuracy"] is None else 100 * r["accuracy"]
        row = (f"| {display_name(act)} | {r['trials']} | {_fmt(acc)}% | "
               f"{_fmt(r['predictability_mean'])} | {_fmt(r['predictability_median'])} |")
        if a.esec is not None:
            e = a.esec[act]
            eacc = None if e["accuracy"] is None else 100 * e["accuracy"]
            thesis = THESIS_TABLE_5_1.get(act)
            row += (f" {_fmt(eacc)}% | {_fmt(e['predictability_mean'])} | "
                    f"{_fmt(e['predictability_median'])} | "
                    f"{_fmt(thesis[0] if thesis else None)} | "
                    f"{_fmt(thesis[1] if thesis else None)} |")
        lines.append(row)
    lines += [
        f"| all | | | {_fmt(a.predictability_mean)} | {_fmt(a.predictability_median)} |",
        "",
        "![speed against accuracy](speed_accuracy.png)",
        "",
        "![learning effect](learning.png)",
        "",
        "![per-person histograms](histograms.png)",
        "",
        "![humans and ESEC](human_vs_esec.png)",
        "",
        "![decision columns](decision_columns.png)",
        "",
    ]
    if a.esec is None:
        lines.append("Without a training set (`--train`) there is no ESEC decision: the "
                     "decision-column plot shows the absolute column of the human decisions.")
    path = root / REPORT_NAME
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path
