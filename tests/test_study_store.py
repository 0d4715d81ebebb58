"""The study database and the app's HTTP interface (without a browser)."""

from __future__ import annotations

from pathlib import Path

import pytest
from starlette.testclient import TestClient

from esec.errors import StudyError
from esec.study import SceneCatalogue, StudyStore, order_for
from esec.study.server import study_app
from study_helpers import write_scene


@pytest.fixture()
def catalogue(tmp_path: Path) -> SceneCatalogue:
    root = tmp_path / "scenes"
    for action in ("chop", "push", "stir"):
        for k in range(3):
            write_scene(root, f"{action}/{action}_{k}.json", action, 1.0 + k)
    return SceneCatalogue(root)


def _register(store: StudyStore, cat: SceneCatalogue, pid: str) -> None:
    store.add_participant(pid, [(s.id, s.label) for s in cat.training],
                          [(s.id, s.label) for s in cat.test])


def test_catalogue_stages(catalogue: SceneCatalogue) -> None:
    assert catalogue.actions == ("chop", "push", "stir")  # the thesis' order
    assert [s.id for s in catalogue.training] == [
        "chop/chop_0.json", "push/push_0.json", "stir/stir_0.json"]
    assert len(catalogue.test) == 6
    assert not {s.id for s in catalogue.training} & {s.id for s in catalogue.test}
    assert catalogue.scene("push/push_2.json").duration == pytest.approx(3.0)


def test_order_is_per_participant_and_stored(catalogue: SceneCatalogue, tmp_path: Path) -> None:
    ids = [s.id for s in catalogue.test]
    assert order_for("ann", ids) == order_for("ann", ids)
    assert sorted(order_for("ann", ids)) == sorted(ids)
    orders = {tuple(order_for(f"p{i}", ids)) for i in range(8)}
    assert len(orders) > 1
    store = StudyStore(tmp_path / "s.sqlite")
    _register(store, catalogue, "ann")
    plan = [sid for sid, _ in StudyStore(tmp_path / "s.sqlite").plan("ann", "test")]
    assert plan == order_for("ann", ids)
    assert store.add_participant("ann", [], []) is False  # exists: unchanged
    assert [sid for sid, _ in store.plan("ann", "test")] == plan


def test_trials_in_order_once_and_after_training(catalogue: SceneCatalogue,
                                                 tmp_path: Path) -> None:
    store = StudyStore(tmp_path / "s.sqlite")
    _register(store, catalogue, "bob")
    with pytest.raises(StudyError, match="training is not finished"):
        store.record_trial("bob", 0, "chop", 1.0)
    with pytest.raises(StudyError, match="not the next one"):
        store.mark_training("bob", 1)
    for i in range(3):
        store.mark_training("bob", i)
    store.mark_training("bob", 2)  # shown again after a reload: no change
    assert store.progress("bob").stage == "test"
    with pytest.raises(StudyError, match="not the next one"):
        store.record_trial("bob", 1, "chop", 1.0)
    first = store.record_trial("bob", 0, "push", 0.75)
    assert store.record_trial("bob", 0, "push", 0.75) == first  # a retried request
    with pytest.raises(StudyError, match="answered already"):
        store.record_trial("bob", 0, "chop", 0.5)
    reopened = StudyStore(tmp_path / "s.sqlite")
    assert reopened.trials() == [first]
    assert reopened.progress("bob").trials_done == 1
    assert first.scene == store.plan("bob", "test")[0][0]


def test_not_a_database(tmp_path: Path) -> None:
    (tmp_path / "x.sqlite").write_text("hello, this is not SQLite" * 20)
    with pytest.raises(StudyError, match="not a usable SQLite database"):
        StudyStore(tmp_path / "x.sqlite")


def test_http_flow(catalogue: SceneCatalogue, tmp_path: Path) -> None:
    store = StudyStore(tmp_path / "s.sqlite")
    client = TestClient(study_app(catalogue, store))
    r = client.post("/participants", content="participant=",
                    headers={"Content-Type": "application/x-www-form-urlencoded"},
                    follow_redirects=False)
    assert r.status_code == 303 and r.headers["location"] == "/p/p001"
    state = client.get("/api/p/p001/state").json()
    assert (state["stage"], state["position"], state["action"]) == ("training", 0, "chop")
    scene = client.get(f"/api/scenes/{state['scene']}").json()
    assert "label" not in scene and len(scene["times"]) == len(scene["tracks"][0])
    for i in range(3):
        state = client.post("/api/p/p001/training", json={"position": i}).json()
    assert state["stage"] == "test"
    r = client.post("/api/p/p001/trials", json={"position": 0, "guess": "Fold", "time": 1})
    assert r.status_code == 409 and "unknown action" in r.json()["error"]
    r = client.post("/api/p/p001/trials", json={"position": 0, "guess": "chop", "time": -1})
    assert r.status_code == 409
    state = client.post("/api/p/p001/trials",
                        json={"position": 0, "guess": "Chop", "time": 0.5}).json()
    assert state["trials_done"] == 1 and state["position"] == 1
    assert [(t.guess, t.time) for t in store.trials("p001")] == [("chop", 0.5)]
    page = client.get("/researcher").text
    assert "p001" in page and "1/6" in page
    assert client.get("/api/progress").json()[0]["trials_done"] == 1
    assert client.get("/api/p/nobody/state").status_code == 404
    assert client.get("/static/three.module.js").status_code == 200
    assert client.get("/static/../pyproject.toml").status_code == 404
