"""The experiment runner behind `esec demo` and docs/experiments (small configuration): its
figures are the ones `esec evaluate` computes on the same data, not text of its own."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from esec.cli import main
from esec.params import PROFILES
from esec.report.experiment import ExperimentConfig, run_experiment


def _summary_rows(summary: str) -> dict[str, tuple[int, str, str]]:
    """method -> (tests, accuracy, predicted) from the summary's method table."""
    rows = {}
    for line in summary.splitlines():
        m = re.match(r"^(\S+)\s+(\d+)\s+(\S+%)\s+(\S+%)\s", line)
        if m:
            rows[m.group(1)] = (int(m.group(2)), m.group(3), m.group(4))
    return rows


@pytest.mark.slow
def test_small_experiment_reports_the_figures_evaluate_computes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = ExperimentConfig(tmp_path / "exp", per_class=3, noise_levels=("low",), cv=2,
                           methods=("esec", "sec"), denoisers=("none", "greedy"), workers=1,
                           params=PROFILES["mavre"], profile="mavre")
    index, summary = run_experiment(cfg)
    data = tmp_path / "exp" / "data" / "low"
    # 3 recordings per class of 10 actions, clean and noisy.
    assert len(list(data.rglob("*.json"))) == 30
    assert len(list((tmp_path / "exp" / "data" / "none").rglob("*.json"))) == 30

    code = main(["evaluate", str(data), "--cv", "2", "--seed", "0", "--method", "esec,sec",
                 "--denoise", "none,greedy", "--workers", "1", "--profile", "mavre",
                 "--json"])
    out, _ = capsys.readouterr()
    assert code == 0
    doc = json.loads(out)
    rows = _summary_rows(summary)
    assert set(rows) == {"esec", "esec+greedy", "sec", "sec+greedy"}
    for name, (tests, acc, pred) in rows.items():
        m = doc["methods"][name]
        # 1 of each class' 3 recordings is tested in each of the 2 repetitions.
        assert tests == m["tests"] == 20
        assert acc == f"{100 * m['accuracy']:.1f}%", name
        assert pred == f"{100 * m['predicted_correctly']:.1f}%", name

    text = index.read_text()
    # Every page the index links to was written (the learned grammar's is `esec noise`'s).
    links = re.findall(r"\]\(([^)#]+)\)", text)
    assert "noise-low.md" in links
    assert all((tmp_path / "exp" / link).is_file() for link in links), links
    assert "| low | greedy |" in text and "| low | viterbi |" in text
    for row in re.findall(r"^\| low \| \w+ \| (\d+) \| (\d+) \|", text, re.M):
        events, false_events = map(int, row)
        assert 0 <= false_events <= events
    low = (tmp_path / "exp" / "noise-low.md").read_text()
    # The report records the profile and every parameter that differs from the default.
    assert "profile = mavre" in low
    assert "dynamic_distance" in low and "event_window" in low
    assert (tmp_path / "exp" / "noise-low-methods.png").stat().st_size > 1000
