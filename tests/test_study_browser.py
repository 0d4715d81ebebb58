"""The study in a real Chromium: a scripted participant completes training and a short
test block, reloading in the middle; the database then holds exactly those trials."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest

from browser_helpers import browser_fixture, page_fixture  # noqa: F401  (fixtures)
from esec.study import SceneCatalogue, StudyStore, order_for
from esec.study.server import study_app
from study_helpers import running, write_scene

ACTIONS = ("chop", "put_on_top", "push")


@pytest.mark.slow
def test_participant_session(tmp_path: Path, page: Any) -> None:
    root = tmp_path / "scenes"
    for action in ACTIONS:
        for k in range(2):  # one for training, one for the test
            write_scene(root, f"{action}/{action}_{k}.json", action, 2.0 + k, shift=0.01 * k)
    catalogue = SceneCatalogue(root)
    store = StudyStore(tmp_path / "study.sqlite")
    # what the scripted participant answers on each test scene (one of them wrong)
    answer = {"chop/chop_1.json": "chop", "push/push_1.json": "put_on_top",
              "put_on_top/put_on_top_1.json": "put_on_top"}
    with running(study_app(catalogue, store)) as url:
        page.goto(url + "/")
        page.fill("#participant", "alice")
        page.click("#start")
        page.wait_for_url(url + "/p/alice")
        for i, action in enumerate(ACTIONS):
            page.wait_for_function(
                f"document.body.dataset.phase === 'training' && "
                f"document.getElementById('progress').textContent.startsWith('training {i}/')")
            assert page.locator("#actions li.highlight").get_attribute("data-action") == action
            page.click("#next")
        order = order_for("alice", sorted(answer))
        assert [sid for sid, _ in store.plan("alice", "test")] == order
        pressed: list[float] = []
        for k, sid in enumerate(order):
            # before the scene can start drawing: the page's clock starts later, so the wall
            # time from here bounds it from above however slowly the polling below returns
            start = time.monotonic()
            if k == 1:  # a reload in the middle resumes at the second test scene
                page.reload()
            page.wait_for_function(
                f"document.body.dataset.phase === 'test' && "
                f"document.getElementById('progress').textContent.endsWith('test {k}/3')")
            assert page.evaluate("window.esecStudy.visibleObjects()") == 4
            time.sleep(0.4)
            page.keyboard.press("Space")
            page.wait_for_selector("body[data-phase='choose']")
            pressed.append(time.monotonic() - start)
            # the objects vanished at the key press; the action list is offered
            assert page.evaluate("window.esecStudy.visibleObjects()") == 0
            assert page.locator("#actions button").count() == 3
            page.click(f"#actions button[data-action='{answer[sid]}']")
            page.wait_for_selector("body[data-phase='pause'], body[data-phase='done']")
            assert len(store.trials("alice")) == k + 1  # written before the answer returned
        page.wait_for_selector("body[data-phase='done']")
        page.goto(url + "/researcher")
        row = page.locator("tr[data-participant='alice'] td.trials").text_content()
        assert row == "3/3"
    trials = store.trials()
    assert [(t.participant, t.index, t.scene, t.guess) for t in trials] == [
        ("alice", k, sid, answer[sid]) for k, sid in enumerate(order)]
    assert [t.correct for t in trials] == [answer[s].startswith(s.split("/")[0]) for s in order]
    for t, wall in zip(trials, pressed, strict=True):
        assert 0.3 < t.time < wall + 0.5  # the page's clock, from the first drawn frame
