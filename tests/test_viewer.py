"""The viewer's data and page (the browser test is test_viewer_browser.py)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from esec.chain import chain_from_recording
from esec.recording import read_recording, recording_from_boxes
from esec.viz import (
    chain_payload,
    column_times,
    scene_payload,
    three_version,
    viewer_page,
    viewer_payload,
)
from study_helpers import write_scene


@pytest.fixture()
def rec_path(tmp_path: Path) -> Path:
    return write_scene(tmp_path, "push/a.json", "push", 4.0)


def _data(html: str) -> dict[str, object]:
    m = re.search(r'<script type="application/json" id="esec-data">(.*?)</script>', html, re.S)
    assert m is not None
    return json.loads(m.group(1))  # type: ignore[no-any-return]


def test_scene_payload_tracks_colours_and_roles(rec_path: Path) -> None:
    rec = read_recording(rec_path)
    chain = chain_from_recording(rec)
    p = scene_payload(rec, chain.roles)
    assert p["duration"] == pytest.approx(4.0)
    assert len(p["times"]) == rec.n_frames == 41
    by_id = {o["id"]: o for o in p["objects"]}
    assert by_id["hand"]["color"] == "#ff0000" and by_id["hand"]["tag"] == "H"
    assert by_id["table"]["role"] == "ground" and by_id["table"]["tag"] == "G"
    assert by_id["c1"]["tag"] in {"1", "2", "3"}  # the touched cube gets a fundamental role
    hand = p["tracks"][[o["id"] for o in p["objects"]].index("hand")]
    box = rec.boxes[0, rec.index("hand")]
    centre = (box[:3] + box[3:]) / 2
    assert hand[0][:3] == pytest.approx(centre, abs=1e-4)
    assert hand[0][3:6] == pytest.approx(box[3:] - box[:3], abs=1e-4)
    assert hand[0][6:] == [1.0, 0.0, 0.0, 0.0]


def test_invisible_frames_are_null() -> None:
    boxes = np.zeros((3, 2, 6))
    boxes[..., 3:] = 1.0
    boxes[1, 1] = np.nan
    rec = recording_from_boxes(["hand", "b"], boxes, roles={"hand": "hand"})
    p = scene_payload(rec)
    assert p["tracks"][1][1] is None and p["tracks"][1][0] is not None
    assert p["objects"][1]["color"] != p["objects"][0]["color"]


def test_chain_payload_has_thesis_rows_and_column_times(rec_path: Path) -> None:
    rec = read_recording(rec_path)
    chain = chain_from_recording(rec)
    c = chain_payload(chain, rec)
    assert [r["pair"] for r in c["rows"][:4]] == ["H, 1", "H, 2", "H, 3", "H, G"]
    assert [c["rows"][i]["block"] for i in (0, 10, 20)] == ["T/N", "SSR", "DSR"]
    assert len(c["columns"]) == chain.n_columns > 2
    assert c["columns"][0] == list(chain.column(0))
    assert c["start_times"] == column_times(chain, rec)
    assert c["start_times"] == sorted(c["start_times"])
    assert c["start_times"][-1] == pytest.approx(rec.times[chain.frames[-1]])
    assert c["roles"]["H"] == "hand" and c["roles"]["G"] == "table"


def test_page_is_self_contained(rec_path: Path) -> None:
    rec = read_recording(rec_path)
    chain = chain_from_recording(rec)
    html = viewer_page(viewer_payload(rec, chain), title="a </script> title")
    # nothing fetched from anywhere: no src=, no href=, no http(s) URL outside comments
    assert not re.search(r"<script[^>]+src=", html)
    assert not re.search(r"<link[^>]+href=", html)
    assert "three.js " + three_version() in html and "MIT License" in html
    assert html.count("</script>") == html.count("<script")
    data = _data(html)
    assert data["chain"]["columns"] == chain_payload(chain, rec)["columns"]  # type: ignore[index]
    assert "a &lt;/script&gt; title" in html


def test_script_closing_text_in_data_is_escaped(rec_path: Path) -> None:
    rec = read_recording(rec_path)
    chain = chain_from_recording(rec)
    payload = viewer_payload(rec, chain)
    payload["scene"]["name"] = "x</script><b>y"
    html = viewer_page(payload)
    assert _data(html)["scene"]["name"] == "x</script><b>y"  # type: ignore[index]
