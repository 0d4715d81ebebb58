"""Serving pages on loopback: one viewer page (``esec view --serve``) or any app."""

from __future__ import annotations

import ipaddress
import socket
from collections.abc import Callable
from typing import Final

import uvicorn
from starlette.applications import Starlette
from starlette.responses import HTMLResponse
from starlette.routing import Route

from esec.errors import ParameterError

__all__ = ["LOOPBACK", "check_port", "page_app", "run_app"]

#: The host servers bind to unless told otherwise.
LOOPBACK: Final = "127.0.0.1"


def check_port(port: int) -> int:
    if not 0 <= port <= 65535:
        raise ParameterError(f"--port: expected 0-65535, got {port}")
    return port


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"


def page_app(html: str) -> Starlette:
    """An app that serves one page at ``/`` (``esec view --serve``)."""

    async def index(request: object) -> HTMLResponse:
        return HTMLResponse(html)

    return Starlette(routes=[Route("/", index)])


def run_app(
    app: Starlette, host: str = LOOPBACK, port: int = 8000,
    announce: Callable[[str], None] | None = None,
) -> None:
    """Serve ``app`` until interrupted. ``announce`` gets the URL once the socket is bound
    (port 0 picks a free port) and a warning line when ``host`` is not a loopback address."""
    check_port(port)
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise ParameterError(f"--host {host} --port {port}: cannot listen there: {exc}") from None
    sock.listen(128)  # connections made right after the announcement wait in the backlog
    bound = sock.getsockname()[1]
    if announce is not None:
        if not _is_loopback(host):
            announce(f"warning: listening on {host}, reachable from other machines")
        shown = f"[{host}]" if ":" in host else host
        announce(f"http://{shown}:{bound}/")
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
    server.run(sockets=[sock])
