"""The viewer page in a real Chromium: it draws the scene (pixels read back from the
canvas) and its matrix grows to the chain's column count."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from browser_helpers import browser_fixture, page_fixture  # noqa: F401  (fixtures)
from esec.chain import chain_from_recording
from esec.recording import read_recording
from esec.viz import viewer_page, viewer_payload
from study_helpers import write_scene

# Share of canvas pixels that differ from the page's background colour #eef0f2.
COUNT_DRAWN = """() => {
  const src = window.esecViewer.canvas;
  const c = document.createElement('canvas');
  c.width = src.width; c.height = src.height;
  const g = c.getContext('2d');
  g.drawImage(src, 0, 0);
  const px = g.getImageData(0, 0, c.width, c.height).data;
  let drawn = 0, red = 0;
  for (let i = 0; i < px.length; i += 4) {
    const d = Math.abs(px[i] - 0xee) + Math.abs(px[i + 1] - 0xf0) + Math.abs(px[i + 2] - 0xf2);
    if (d > 30) drawn++;
    if (px[i] > 150 && px[i + 1] < 80 && px[i + 2] < 80) red++;
  }
  return [drawn / (px.length / 4), red];
}"""


@pytest.mark.slow
def test_viewer_draws_and_matrix_grows(tmp_path: Path, page: Any) -> None:
    path = write_scene(tmp_path, "push/a.json", "push", 3.0)
    rec = read_recording(path)
    chain = chain_from_recording(rec)
    page_file = tmp_path / "view.html"
    page_file.write_text(viewer_page(viewer_payload(rec, chain)))
    page.goto(page_file.as_uri())
    page.wait_for_selector("body[data-ready='1']")
    assert page.evaluate("window.esecViewer.columns()") == 1
    drawn, red = page.evaluate(COUNT_DRAWN)
    assert drawn > 0.02  # the table and the cubes cover part of the view
    assert red > 20  # the hand is drawn in its recorded red
    page.evaluate("window.esecViewer.seek(1e9)")
    assert page.evaluate("window.esecViewer.columns()") == chain.n_columns
    assert page.locator("#matrix thead th.col").count() == chain.n_columns
    assert page.locator("#matrix tbody tr").count() == 30
    assert page.locator("#matrix td.current").count() == 30
    current = page.locator("#matrix thead th.col.current").text_content()
    assert current == str(chain.n_columns)
    mid = rec.times[chain.frames[2]] + 1e-3
    page.evaluate(f"window.esecViewer.seek({mid})")
    assert page.evaluate("window.esecViewer.columns()") == 3
    # play runs the clock forward
    page.click("#play")
    page.wait_for_function("window.esecViewer.time() > %f" % (mid + 0.2))
    page.click("#play")
    assert not page.evaluate("window.esecViewer.playing()")


@pytest.mark.slow
def test_viewer_shows_belief_and_decision(tmp_path: Path, page: Any) -> None:
    from esec.viz import timed_prediction, train_classifier

    for k, action in enumerate(("push", "chop")):
        write_scene(tmp_path / "train", f"{action}/t.json", action, 3.0 + 2 * k)
    path = write_scene(tmp_path, "push/a.json", "push", 3.0, shift=0.02)
    rec = read_recording(path)
    chain = chain_from_recording(rec)
    tp = timed_prediction(train_classifier(tmp_path / "train"), rec, chain)
    page_file = tmp_path / "view.html"
    page_file.write_text(viewer_page(viewer_payload(rec, chain, tp.payload(rec.label))))
    page.goto(page_file.as_uri())
    page.wait_for_selector("body[data-ready='1']")
    assert page.locator("#belief polyline").count() == 2
    if tp.time > 0:
        assert page.text_content("#decision") == "undecided"
    page.evaluate(f"window.esecViewer.seek({tp.time})")
    text = page.text_content("#decision") or ""
    assert text.startswith(f"decided: {tp.label} at column {tp.column} ")
    assert page.locator("#belief line.decision").get_attribute("visibility") == "visible"
