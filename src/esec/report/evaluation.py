"""The evaluation report: a markdown file with PNG plots, our figures beside the thesis'.

Plots: the confusion matrix of each method, the per-class frame-based prediction power of
every method (like thesis Fig. 10), and heat maps of one extracted chain per class. Tables
set our numbers beside the thesis' Table 5.1 (the VR set, chapter 5), §5.3 (MANIAC
classification) and §5.4.2 (MANIAC/KIT prediction). All files are written atomically.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np

from esec import thesis
from esec.chain import N_ROWS, ROW_LABELS, Chain
from esec.fileio import atomic_write_bytes, atomic_write_text
from esec.learn.samples import Sample
from esec.report.maniac import THESIS_MANIAC_KEY, maniac_table
from esec.symbols import Symbol

__all__ = ["THESIS_TABLE_5_1", "curve_table", "plot_curve", "summary_table", "write_report"]

#: The thesis' figures this report sets ours beside (cited in :mod:`esec.thesis`).
THESIS_TABLE_5_1: Final[Mapping[str, tuple[float, float]]] = thesis.TABLE_5_1
THESIS_TABLE_5_1_TOTAL: Final = thesis.TABLE_5_1_TOTAL
THESIS_PREDICTION: Final[Mapping[str, Mapping[str, tuple[float, float]]]] = thesis.PREDICTION
THESIS_CLASSIFICATION: Final[Mapping[str, tuple[float, float]]] = thesis.CLASSIFICATION


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}%"


def _pp(x: float | None) -> str:
    return "–" if x is None else f"{x:.1f}%"


def summary_table(doc: Mapping[str, Any]) -> str:
    """A plain-text table of every method: accuracy, share predicted correctly, P_F."""
    methods: Mapping[str, Any] = doc.get("methods") or {doc.get("method", "esec"): doc}
    head = f"{'method':<14} {'tests':>5} {'accuracy':>9} {'predicted':>9} {'P_F mean':>9} " \
           f"{'P_F median':>10}"
    lines = [head, "-" * len(head)]
    for name, m in methods.items():
        lines.append(
            f"{name:<14} {m['tests']:>5} {_pct(m['accuracy']):>9} "
            f"{_pct(m['predicted_correctly']):>9} {_pp(m['prediction_power_mean']):>9} "
            f"{_pp(m['prediction_power_median']):>10}"
        )
    first = next(iter(methods.values()))
    classes = list(first["per_class"])
    lines.append("")
    lines.append("per class (P_F mean among correct predictions):")
    lines.append(f"{'class':<12} " + " ".join(f"{n:>14}" for n in methods))
    for c in classes:
        cells = []
        for m in methods.values():
            pc = m["per_class"].get(c, {})
            cells.append(f"{_pct(pc.get('accuracy'))}/{_pp(pc.get('prediction_power_mean'))}")
        lines.append(f"{c:<12} " + " ".join(f"{x:>14}" for x in cells))
    lines.append("(cells: accuracy / P_F mean)")
    beside = doc.get(THESIS_MANIAC_KEY)
    if beside:
        lines += ["", "beside the thesis' MANIAC figures (§5.3 Fig. 8 accuracy noisy / "
                  "denoised; §5.4.2 Fig. 10 predicted correctly, P_F):", maniac_table(beside)]
    return "\n".join(lines)


def curve_table(doc: Mapping[str, Any]) -> str:
    """The earliness/accuracy curve of every calibrated method as plain text: at each
    belief threshold the share predicted correctly, the mean P_F of the right answers and
    the share decided before the end; the fitted operating point last ("" when no method
    has a curve)."""
    methods: Mapping[str, Any] = doc.get("methods") or {doc.get("method", "esec"): doc}
    blocks = []
    for name, m in methods.items():
        if not m.get("curve"):
            continue
        op = m["operating_point"]
        # The method named inside the sentence: a leading "esec:" reads as the program's
        # own message prefix.
        lines = [f"earliness/accuracy of {name} over belief thresholds",
                 f"{'threshold':>10} {'predicted':>9} {'P_F mean':>9} {'decided early':>13}"]
        for p in m["curve"]:
            lines.append(f"{p['belief_threshold']:>10.4f} {_pct(p['predicted_correctly']):>9} "
                         f"{_pp(p['prediction_power_mean']):>9} {_pct(p['decided_early']):>13}")
        tau = op["belief_threshold"]
        lines.append(f"{'fitted':>10} {_pct(op['predicted_correctly']):>9} "
                     f"{_pp(op['prediction_power_mean']):>9}   (operating point: mean fitted "
                     f"threshold {'–' if tau is None else f'{tau:.4f}'})")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def plot_curve(doc: Mapping[str, Any], path: str | Path) -> None:
    """Predicted correctly against mean P_F over the belief thresholds, one line per
    calibrated method, the fitted operating point marked; the format follows the file's
    extension (:func:`esec.report.figures.save_figure`)."""
    from esec.report.figures import pyplot, save_figure

    plt = pyplot()
    methods: Mapping[str, Any] = doc.get("methods") or {doc.get("method", "esec"): doc}
    fig, ax = plt.subplots(figsize=(6, 4.2))
    labelled: list[tuple[float, float]] = []  # where threshold labels already stand
    for name, m in methods.items():
        if not m.get("curve"):
            continue
        pts = [p for p in m["curve"] if p["prediction_power_mean"] is not None]
        x = [p["prediction_power_mean"] for p in pts]
        y = [100 * p["predicted_correctly"] for p in pts]
        (line,) = ax.plot(x, y, marker="o", ms=3, label=name)
        for p, xi, yi in zip(pts, x, y, strict=True):
            if p["belief_threshold"] in (0.5, 0.9, 0.99, 0.999) and _room(labelled, xi, yi):
                labelled.append((xi, yi))
                ax.annotate(f"{p['belief_threshold']:g}", (xi, yi), fontsize=7,
                            textcoords="offset points", xytext=(3, 3))
        op = m["operating_point"]
        if op["prediction_power_mean"] is not None and op["predicted_correctly"] is not None:
            ax.plot([op["prediction_power_mean"]], [100 * op["predicted_correctly"]],
                    marker="*", ms=14, color=line.get_color(), markeredgecolor="black",
                    linestyle="none", label=f"{name}: fitted threshold")
        if m.get("accuracy") is not None:
            ax.axhline(100 * m["accuracy"], color=line.get_color(), linestyle=":",
                       linewidth=1, label=f"{name}: whole-chain accuracy")
    ax.set_xlabel("mean prediction power P_F of the right answers (%)")
    ax.set_ylabel("predicted correctly (%)")
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 103)  # an accuracy line at 100 % stays visible
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("earliness against correctness over belief thresholds")
    save_figure(fig, path)
    plt.close(fig)


def _room(labelled: Sequence[tuple[float, float]], x: float, y: float) -> bool:
    """Whether a threshold label at (x, y) (percent on both axes) stands clear of those
    already written: labels of nearby points, of one curve or of two, would overprint."""
    return all(abs(x - a) > 6.0 or abs(y - b) > 3.0 for a, b in labelled)


def _pyplot() -> Any:
    """matplotlib's pyplot on the file-only Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())


def _plot_confusion(name: str, m: Mapping[str, Any], path: Path) -> None:
    plt = _pyplot()

    labels = m["confusion"]["labels"]
    mat = np.asarray(m["confusion"]["matrix"], dtype=float)
    rows = mat.sum(axis=1, keepdims=True)
    share = np.divide(mat, rows, out=np.zeros_like(mat), where=rows > 0)
    fig, ax = plt.subplots(figsize=(1 + 0.6 * len(labels), 1 + 0.55 * len(labels)))
    ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
    ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right")
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(f"{name}: classification (share of each true class)")
    for i in range(len(labels)):
        for j in range(len(labels)):
            if share[i, j] > 0:
                ax.text(j, i, f"{100 * share[i, j]:.0f}", ha="center", va="center",
                        color="white" if share[i, j] > 0.6 else "black", fontsize=7)
    _save(fig, path)
    plt.close(fig)


def _plot_power(methods: Mapping[str, Any], path: Path) -> None:
    plt = _pyplot()

    first = next(iter(methods.values()))
    classes = list(first["per_class"])
    width = 0.8 / (len(methods) + 1)
    fig, ax = plt.subplots(figsize=(max(6, 1.1 * len(classes)), 4))
    x = np.arange(len(classes))
    for k, (name, m) in enumerate(methods.items()):
        vals = [m["per_class"][c]["prediction_power_mean"] or 0.0 for c in classes]
        ax.bar(x + k * width, vals, width, label=name)
    thesis = [THESIS_TABLE_5_1.get(c, (np.nan, np.nan))[0] for c in classes]
    if not all(np.isnan(thesis)):
        ax.bar(x + len(methods) * width, thesis, width, label="thesis Table 5.1 (ESEC)",
               color="lightgrey", edgecolor="grey")
    ax.set_xticks(x + 0.4 - width / 2, classes, rotation=30, ha="right")
    ax.set_ylabel("prediction power P_F (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=8)
    ax.set_title("frame-based prediction power among correct predictions (cf. thesis Fig. 10)")
    _save(fig, path)
    plt.close(fig)


def _plot_methods(methods: Mapping[str, Any], path: Path) -> None:
    """Mean P_F per method, ours beside the thesis' MANIAC and KIT figures (Fig. 10)."""
    plt = _pyplot()

    names = list(methods)
    ours = [methods[n]["prediction_power_mean"] or 0.0 for n in names]
    maniac = [THESIS_PREDICTION["MANIAC"].get(n.split("+")[0], (np.nan, 0))[0] for n in names]
    kit = [THESIS_PREDICTION["KIT"].get(n.split("+")[0], (np.nan, 0))[0] for n in names]
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(max(5, 1.2 * len(names)), 3.6))
    ax.bar(x - 0.27, ours, 0.27, label="esec (this data)")
    ax.bar(x, maniac, 0.27, label="thesis MANIAC", color="lightgrey", edgecolor="grey")
    ax.bar(x + 0.27, kit, 0.27, label="thesis KIT", color="white", edgecolor="grey",
           hatch="//")
    ax.set_xticks(x, names, rotation=20, ha="right")
    ax.set_ylabel("mean P_F among correct predictions (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=8)
    ax.set_title("prediction power per method beside thesis Fig. 10")
    _save(fig, path)
    plt.close(fig)


def _chain_legend(fig: Any, chains: Sequence[Chain], plt: Any) -> None:
    """A colour legend of the symbols that occur in ``chains`` (the colours of the
    ``tab20`` map the chain images use), named as in :mod:`esec.vocabulary`."""
    from matplotlib.patches import Patch

    from esec.vocabulary import MEANING

    used = sorted({Symbol(int(v)) for c in chains for v in np.unique(c.matrix)})
    cmap = plt.get_cmap("tab20")
    top = len(Symbol) - 1
    handles = [Patch(facecolor=cmap(int(s) / top), edgecolor="black", linewidth=0.3,
                     label=f"{s.name}: {MEANING[s].split(' (')[0].split(':')[0]}")
               for s in used]
    fig.legend(handles=handles, loc="lower center", ncol=min(6, len(handles)), fontsize=7,
               frameon=False, bbox_to_anchor=(0.5, -0.02))


def _plot_chains(samples: Sequence[Sample], path: Path) -> None:
    plt = _pyplot()

    chosen: dict[str, Chain] = {}
    for s in samples:
        chosen.setdefault(s.label, s.chain)
    n = len(chosen)
    cols = min(5, n)
    rows_ = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows_, cols, figsize=(3.2 * cols, 4.2 * rows_), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (label, chain) in zip(axes.ravel(), sorted(chosen.items()), strict=False):
        ax.axis("on")
        ax.imshow(chain.matrix, aspect="auto", cmap="tab20", vmin=0, vmax=len(Symbol) - 1,
                  interpolation="nearest")
        ax.set_title(f"{label} ({chain.n_columns} columns)", fontsize=9)
        ax.set_yticks(range(0, N_ROWS, 5), [ROW_LABELS[r] for r in range(0, N_ROWS, 5)],
                      fontsize=6)
        ax.set_xticks([])
    fig.suptitle("extracted ESECs, one recording per class (colour = relation symbol)")
    _chain_legend(fig, [c for _, c in sorted(chosen.items())], plt)
    _save(fig, path)
    plt.close(fig)


def report_markdown(doc: Mapping[str, Any], images: Mapping[str, str]) -> str:
    methods: Mapping[str, Any] = doc["methods"]
    out: list[str] = ["# Recognition and prediction report", ""]
    setup = dict(doc.get("setup", {}))
    changed = setup.pop("parameters", None)
    out.append("Setup: " + ", ".join(f"{k} = {v}" for k, v in setup.items()) + ".")
    if changed is not None:
        out += ["", "Parameters that differ from the defaults (`esec.Params()`): "
                + (", ".join(f"`{k} = {v}`" for k, v in changed.items()) or "none") + "."]
    out += ["", "## Summary", "", "```", summary_table(doc), "```", ""]
    out += ["![prediction power per class](" + images["power"] + ")", "",
            "![prediction power per method beside the thesis](" + images["methods"] + ")", ""]
    esec = methods.get("esec")
    if esec is not None:
        out += ["## ESEC prediction power per class beside thesis Table 5.1 (VR set)", "",
                "| class | ours mean | ours median | thesis mean | thesis median |",
                "| --- | --- | --- | --- | --- |"]
        for c, pc in esec["per_class"].items():
            t = THESIS_TABLE_5_1.get(c)
            out.append(
                f"| {c} | {_pp(pc['prediction_power_mean'])} | "
                f"{_pp(pc['prediction_power_median'])} | "
                f"{_pp(t[0]) if t else '–'} | {_pp(t[1]) if t else '–'} |"
            )
        out.append(
            f"| total | {_pp(esec['prediction_power_mean'])} | "
            f"{_pp(esec['prediction_power_median'])} | {_pp(THESIS_TABLE_5_1_TOTAL[0])} | "
            f"{_pp(THESIS_TABLE_5_1_TOTAL[1])} |"
        )
        out.append("")
    out += ["## Methods beside the thesis' real-data figures (§5.3, §5.4.2)", "",
            "| method | ours: accuracy | ours: predicted correctly | ours: P_F mean | "
            "thesis MANIAC: accuracy noisy/denoised | thesis MANIAC: P_F (predicted) | "
            "thesis KIT: P_F (predicted) |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, m in methods.items():
        base = name.split("+")[0]
        cls = THESIS_CLASSIFICATION.get(base)
        man = THESIS_PREDICTION["MANIAC"].get(base)
        kit = THESIS_PREDICTION["KIT"].get(base)
        out.append(
            f"| {name} | {_pct(m['accuracy'])} | {_pct(m['predicted_correctly'])} | "
            f"{_pp(m['prediction_power_mean'])} | "
            f"{f'{cls[0]}% / {cls[1]}%' if cls else '–'} | "
            f"{f'{man[0]}% ({man[1]}%)' if man else '–'} | "
            f"{f'{kit[0]}% ({kit[1]}%)' if kit else '–'} |"
        )
    out.append("")
    curve = curve_table(doc)
    if curve:
        out += ["## Earliness against correctness (calibrated rule)", "", "```", curve, "```",
                "", "![earliness/accuracy curve](" + images["curve"] + ")", ""]
    beside = doc.get(THESIS_MANIAC_KEY)
    if beside:
        out += ["## MANIAC demonstrations beside the thesis (§5.3 Fig. 8, §5.4.2 Fig. 10)", "",
                "Thesis accuracy: noisy tables beside a method without denoiser, noise-reduced "
                "ones beside greedy and viterbi.", "", maniac_table(beside, markdown=True), ""]
    out += ["## Confusion matrices", ""]
    for name in methods:
        out += [f"![confusion {name}](" + images[f"confusion:{name}"] + ")", ""]
    out += ["## Extracted chains", "", "![chains](" + images["chains"] + ")", ""]
    return "\n".join(out)


def write_report(path: Path, doc: Mapping[str, Any], samples: Sequence[Sample]) -> None:
    """Write ``path`` (markdown) and its PNGs beside it (``<stem>-*.png``)."""
    path = Path(path)
    stem = path.stem
    folder = path.parent
    images: dict[str, str] = {"power": f"{stem}-power.png", "chains": f"{stem}-chains.png",
                              "methods": f"{stem}-methods.png"}
    methods: Mapping[str, Any] = doc["methods"]
    for name, m in methods.items():
        safe = name.replace("+", "-")
        images[f"confusion:{name}"] = f"{stem}-confusion-{safe}.png"
        _plot_confusion(name, m, folder / images[f"confusion:{name}"])
    _plot_power(methods, folder / images["power"])
    _plot_methods(methods, folder / images["methods"])
    _plot_chains(samples, folder / images["chains"])
    if curve_table(doc):
        images["curve"] = f"{stem}-curve.png"
        plot_curve(doc, folder / images["curve"])
    atomic_write_text(path, report_markdown(doc, images))
