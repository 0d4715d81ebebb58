"""The study in the browser (thesis ch. 5, "Experiment Process"), as a Starlette app.

A participant gets an id, watches the training stage (one scene per action, its name
highlighted in the list), then the test scenes in their stored order. A key press stops a
test scene: every object vanishes and the reaction time is taken; the participant then picks
the action. Each answer is written to the database before the request that carried it is
answered; a reload asks the server where the participant is and carries on from there.
``/researcher`` shows everyone's progress.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from html import escape
from importlib import resources
from typing import Any, Final
from urllib.parse import parse_qs

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from starlette.routing import Route

from esec.errors import EsecError, StudyError
from esec.study.results import check_participant_id
from esec.study.scenes import SceneCatalogue, display_name
from esec.study.store import StudyStore
from esec.viz.page import THREE_FILES, json_for_script, static_bytes

__all__ = ["study_app"]
_STUDY_STATIC: Final = ("study.js", "study.css", "study.html", "researcher.html", "start.html")
_VIZ_STATIC: Final = (*THREE_FILES, "player.js")


def _study_static(name: str) -> bytes:
    return resources.files("esec.study").joinpath("static", name).read_bytes()


def _fill(template: str, parts: Mapping[str, str]) -> str:
    return re.sub(r"@([A-Z]+)@", lambda m: parts[m.group(1)], template)


def study_app(catalogue: SceneCatalogue, store: StudyStore) -> Starlette:
    """The app serving ``catalogue``'s scenes and writing to ``store``."""
    actions = [{"label": a, "name": display_name(a)} for a in catalogue.actions]
    training = [(s.id, s.label) for s in catalogue.training]
    test = [(s.id, s.label) for s in catalogue.test]

    def error(exc: EsecError, status: int = 409) -> JSONResponse:
        msg = exc.message if isinstance(exc, StudyError) else str(exc)
        return JSONResponse({"error": msg}, status_code=status)

    def state(pid: str) -> dict[str, Any]:
        prog = store.progress(pid)
        out: dict[str, Any] = {
            "participant": pid, "stage": prog.stage, "actions": actions,
            "training_total": prog.training_total, "training_done": prog.training_done,
            "trials_total": prog.trials_total, "trials_done": prog.trials_done,
        }
        if prog.stage == "training":
            sid, label = store.plan(pid, "training")[prog.training_done]
            out.update(position=prog.training_done, scene=sid, action=label)
        elif prog.stage == "test":
            sid, _ = store.plan(pid, "test")[prog.trials_done]
            out.update(position=prog.trials_done, scene=sid)
        return out

    async def start_page(request: Request) -> Response:
        html = _fill(_study_static("start.html").decode(), {
            "SCENES": str(len(catalogue.scenes)), "ACTIONS": str(len(actions)),
        })
        return HTMLResponse(html)

    async def new_participant(request: Request) -> Response:
        # A plain urlencoded form: parsed here, so that no multipart parser is needed.
        form = parse_qs((await request.body()).decode("utf-8", "replace"))
        raw = (form.get("participant") or [""])[0].strip()
        try:
            pid = check_participant_id(raw) if raw else store.new_participant_id()
            store.add_participant(pid, training, test)
        except EsecError as exc:
            return HTMLResponse(f"<p>{escape(str(exc))}</p><p><a href='/'>back</a></p>", 400)
        return RedirectResponse(f"/p/{pid}", status_code=303)

    async def participant_page(request: Request) -> Response:
        pid = request.path_params["pid"]
        try:
            store.progress(pid)
        except EsecError:
            return RedirectResponse("/", status_code=303)
        html = _fill(_study_static("study.html").decode(), {
            "PID": escape(pid), "PIDJSON": json_for_script(pid),
        })
        return HTMLResponse(html)

    async def get_state(request: Request) -> Response:
        try:
            return JSONResponse(state(request.path_params["pid"]))
        except EsecError as exc:
            return error(exc, 404)

    async def get_scene(request: Request) -> Response:
        try:
            payload = catalogue.payload(request.path_params["sid"])
        except EsecError as exc:
            return error(exc, 404)
        payload.pop("label", None)  # the participant must not be told the answer
        payload.pop("name", None)
        return Response(json_for_script(payload), media_type="application/json")

    async def _body(request: Request) -> dict[str, Any]:
        try:
            body = json.loads(await request.body())
        except ValueError:
            raise StudyError("request", 0, "expected a JSON object") from None
        if not isinstance(body, dict):
            raise StudyError("request", 0, "expected a JSON object")
        return body

    def _position(body: Mapping[str, Any]) -> int:
        pos = body.get("position")
        if isinstance(pos, bool) or not isinstance(pos, int) or pos < 0:
            raise StudyError("request", 0, f"position: expected a whole number >= 0, got {pos!r}")
        return pos

    async def post_training(request: Request) -> Response:
        pid = request.path_params["pid"]
        try:
            body = await _body(request)
            store.mark_training(pid, _position(body))
            return JSONResponse(state(pid))
        except EsecError as exc:
            return error(exc)

    async def post_trial(request: Request) -> Response:
        pid = request.path_params["pid"]
        try:
            body = await _body(request)
            pos = _position(body)
            guess = catalogue.action(str(body.get("guess", "")))
            if guess is None:
                raise StudyError("request", 0, f"guess: unknown action {body.get('guess')!r}")
            seconds = body.get("time")
            if (isinstance(seconds, bool) or not isinstance(seconds, int | float)
                    or not math.isfinite(seconds) or seconds < 0):
                raise StudyError("request", 0, f"time: expected seconds >= 0, got {seconds!r}")
            store.record_trial(pid, pos, guess, float(seconds))
            return JSONResponse(state(pid))
        except EsecError as exc:
            return error(exc)

    async def researcher(request: Request) -> Response:
        rows = []
        for p in store.all_progress():
            acc = f"{100 * p.correct / p.trials_done:.0f}%" if p.trials_done else "-"
            rows.append(
                f"<tr data-participant='{escape(p.participant)}'><td>{escape(p.participant)}"
                f"</td><td>{p.stage}</td><td>{p.training_done}/{p.training_total}</td>"
                f"<td class='trials'>{p.trials_done}/{p.trials_total}</td><td>{acc}</td></tr>"
            )
        html = _fill(_study_static("researcher.html").decode(), {
            "ROWS": "\n".join(rows) or "<tr><td colspan='5'>no participants yet</td></tr>",
            "SCENES": str(len(catalogue.scenes)),
        })
        return HTMLResponse(html)

    async def progress(request: Request) -> Response:
        return JSONResponse([
            {"participant": p.participant, "stage": p.stage, "training_done": p.training_done,
             "training_total": p.training_total, "trials_done": p.trials_done,
             "trials_total": p.trials_total, "correct": p.correct}
            for p in store.all_progress()
        ])

    async def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name in _VIZ_STATIC:
            data = static_bytes(name)
        elif name in _STUDY_STATIC:
            data = _study_static(name)
        else:
            return Response("not found", status_code=404)
        kind = {"js": "text/javascript", "css": "text/css"}.get(name.rsplit(".", 1)[-1],
                                                                "text/plain")
        return Response(data, media_type=kind, headers={"Cache-Control": "max-age=3600"})

    return Starlette(routes=[
        Route("/", start_page),
        Route("/participants", new_participant, methods=["POST"]),
        Route("/p/{pid}", participant_page),
        Route("/api/p/{pid}/state", get_state),
        Route("/api/p/{pid}/training", post_training, methods=["POST"]),
        Route("/api/p/{pid}/trials", post_trial, methods=["POST"]),
        Route("/api/scenes/{sid:path}", get_scene),
        Route("/api/progress", progress),
        Route("/researcher", researcher),
        Route("/static/{name}", static),
    ])
