"""The viewer page: one self-contained HTML file (three.js, scripts and data inline).

three.js is shipped inside esec (``esec/viz/static``: the npm package's module build and its
licence, version in ``THREE_VERSION``) so that the page works offline and from ``file://``.
"""

from __future__ import annotations

import json
import re
from functools import cache
from html import escape
from importlib import resources
from typing import Any, Final

from esec.chain import Chain
from esec.recording import Recording
from esec.viz.matrix import chain_payload
from esec.viz.scene import scene_payload

__all__ = ["THREE_FILES", "static_bytes", "static_text", "three_version", "viewer_page",
           "viewer_payload"]

#: The three.js files the pages load, as the npm package ships them.
THREE_FILES: Final = ("three.module.js", "three.core.js")
_SLOT: Final = re.compile(r"@([A-Z]+)@")


@cache
def static_bytes(name: str) -> bytes:
    """A file of ``esec/viz/static``."""
    return resources.files("esec.viz").joinpath("static", name).read_bytes()


def static_text(name: str) -> str:
    return static_bytes(name).decode("utf-8")


def three_version() -> str:
    """The shipped three.js version, e.g. ``0.187.0``."""
    return static_text("THREE_VERSION").split()[1]


def json_for_script(value: Any) -> str:
    """JSON that is safe inside a ``<script>`` element (no ``</`` can close it)."""
    return json.dumps(value, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def viewer_payload(
    rec: Recording, chain: Chain, belief: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Everything the viewer draws: the scene, its ESEC and (optionally) the belief."""
    return {
        "scene": scene_payload(rec, chain.roles),
        "chain": chain_payload(chain, rec),
        "belief": belief,
    }


def viewer_page(payload: dict[str, Any], title: str = "") -> str:
    """The HTML of the viewer for ``payload`` (from :func:`viewer_payload`)."""
    three = "\n".join(
        f'<script type="text/plain" id="three-{name.split(".")[1]}">{static_text(name)}</script>'
        for name in THREE_FILES
    )
    parts = {
        "TITLE": escape(title or str(payload["scene"]["name"])),
        "CSS": static_text("viewer.css"),
        "DATA": json_for_script(payload),
        "THREE": f"<!-- three.js {three_version()} (MIT licence, below) -->\n{three}\n"
                 f"<!--\n{escape(static_text('THREE_LICENSE'))}\n-->",
        "PLAYER": static_text("player.js"),
        "VIEWER": static_text("viewer.js"),
        "LOADER": 'window.EsecPlayer.loadInlineThree("three-core", "three-module")',
    }
    # One pass over the template only: inlined text is never scanned for slots.
    return _SLOT.sub(lambda m: parts[m.group(1)], static_text("viewer.html"))
