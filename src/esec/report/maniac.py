"""esec's MANIAC evaluation beside the thesis' MANIAC figures (thesis §5.3 Fig. 8, §5.4.2
Fig. 10), for ``esec evaluate ROOT --from maniac-graph``.

The thesis' figures come from :mod:`esec.thesis` (read when a row is made, never copied);
esec's are the evaluation's own. The thesis classifies noisy tables and noise-reduced ones
(greedy, §4.6): a method without a denoiser stands beside the noisy figure, one with a
denoiser (greedy or viterbi) beside the noise-reduced one. The thesis' prediction figures
(P_F and the share predicted correctly) do not say whether the tables were denoised; they
stand beside every variant of their method.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from esec import thesis

__all__ = ["THESIS_MANIAC_KEY", "beside_thesis_maniac", "maniac_table"]

#: The key of the comparison in the ``--json`` document of ``esec evaluate``.
THESIS_MANIAC_KEY = "beside_thesis_maniac"


def _thesis_row(name: str) -> dict[str, Any]:
    base, _, denoiser = name.partition("+")
    cls = thesis.CLASSIFICATION.get(base)
    pred = thesis.PREDICTION["MANIAC"].get(base)
    return {
        # accuracy and the share predicted correctly as fractions, like esec's; P_F on
        # the thesis' percent scale, like esec's prediction_power_mean
        "accuracy": None if cls is None else round((cls[1] if denoiser else cls[0]) / 100, 6),
        "accuracy_of": None if cls is None else ("denoised" if denoiser else "noisy"),
        "predicted_correctly": None if pred is None else round(pred[1] / 100, 6),
        "prediction_power_mean": None if pred is None else pred[0],
    }


def beside_thesis_maniac(methods: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per evaluated method (``esec``, ``sec+greedy``, ``hmm``, ...): esec's
    accuracy, share predicted correctly and mean P_F from the evaluation (``ours``), and
    the thesis' MANIAC figures of the same method (``thesis``; ``None`` where the thesis
    gives none)."""
    rows: list[dict[str, Any]] = []
    for name, m in methods.items():
        rows.append({
            "method": name,
            "ours": {
                "accuracy": m["accuracy"],
                "predicted_correctly": m["predicted_correctly"],
                "prediction_power_mean": m["prediction_power_mean"],
            },
            "thesis": _thesis_row(name),
        })
    return rows


def _share(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.2f}%"


def _pp(x: float | None) -> str:
    return "–" if x is None else f"{x:.2f}%"


def maniac_table(rows: Sequence[Mapping[str, Any]], markdown: bool = False) -> str:
    """The rows of :func:`beside_thesis_maniac` as plain text (or a markdown table)."""
    head = ["method", "accuracy", "thesis accuracy", "predicted", "thesis predicted",
            "P_F mean", "thesis P_F"]
    body = []
    for r in rows:
        o, t = r["ours"], r["thesis"]
        acc_t = _share(t["accuracy"]) + (f" ({t['accuracy_of']})" if t["accuracy_of"] else "")
        body.append([r["method"], _share(o["accuracy"]), acc_t, _share(o["predicted_correctly"]),
                     _share(t["predicted_correctly"]), _pp(o["prediction_power_mean"]),
                     _pp(t["prediction_power_mean"])])
    if markdown:
        return "\n".join(["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
                         + ["| " + " | ".join(b) + " |" for b in body])
    widths = [max(len(x[k]) for x in [head, *body]) for k in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(x, widths, strict=True)).rstrip()
             for x in [head, *body]]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)
