"""Small study fixtures written by the tests themselves: cube scenes in the recording
format (a hand comes down on a cube, carries it along and leaves), and a threaded server."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import uvicorn

HAND = 0.08
CUBE = 0.06


def scene_doc(label: str, duration: float, fps: float = 10.0, shift: float = 0.0) -> dict[str, Any]:
    """A recording of ``duration`` seconds: the hand reaches the cube by 30 % of the scene,
    moves it along x until 70 %, then rises away. ``shift`` moves the whole scene."""
    n = round(duration * fps) + 1
    frames = []
    for f in range(n):
        u = f / (n - 1)
        cube_x = shift + (0.0 if u < 0.3 else 0.25 * (min(u, 0.7) - 0.3) / 0.4)
        if u < 0.3:
            hx, hz = shift + 0.5 - (0.5 - CUBE / 2) * u / 0.3 - HAND / 2, 0.3 - 0.24 * u / 0.3
        elif u < 0.7:
            hx, hz = cube_x + CUBE / 2 - HAND / 2, CUBE
        else:
            hx, hz = cube_x + CUBE / 2 - HAND / 2, CUBE + 0.6 * (u - 0.7)
        frames.append({
            "t": round(f / fps, 6),
            "objects": {
                "table": {"box": [-0.6 + shift, -0.5, -0.04, 0.9 + shift, 0.5, 0.0]},
                "c1": {"box": [cube_x, 0.0, 0.0, cube_x + CUBE, CUBE, CUBE]},
                "c2": {"box": [shift - 0.3, 0.2, 0.0, shift - 0.3 + CUBE, 0.2 + CUBE, CUBE]},
                "hand": {"box": [hx, -0.01, hz, hx + HAND, -0.01 + HAND, hz + HAND]},
            },
        })
    return {
        "format": "esec.recording/1", "fps": fps, "units": "m", "up": "+z", "label": label,
        "objects": [
            {"id": "hand", "role": "hand", "color": "#ff0000"},
            {"id": "table", "role": "ground", "color": "#8b6b4a"},
            {"id": "c1", "color": "#2a7fff"},
            {"id": "c2", "color": "#22aa44"},
        ],
        "frames": frames,
    }


def write_scene(root: Path, rel: str, label: str, duration: float, **kw: Any) -> Path:
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(scene_doc(label, duration, **kw)))
    return path


@contextmanager
def running(app: Any) -> Iterator[str]:
    """Serve ``app`` on a free loopback port in a thread; yields the base URL."""
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:  # bounded: the server starts in well under a second
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("test server did not start")
        time.sleep(0.02)
    port = server.servers[0].sockets[0].getsockname()[1]
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=10)
