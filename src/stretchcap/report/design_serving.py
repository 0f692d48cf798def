"""The design page's server: a Bokeh server behind a gate of our own (trust round two, item 8).

Bokeh checks only the Origin of a websocket. The :class:`Gate` adds, as a Tornado hook
(:meth:`tornado.web.Application.find_handler`) in front of every request:

- the Host header: only 127.0.0.1, localhost and the names given (``--allow-host``), else
  403, so that a page of another site that rebinds its name to 127.0.0.1 gets nothing;
- a session limit (:data:`stretchcap.paper.PAGE_MAX_SESSIONS`): a page load beyond it is
  answered at once with 503, and sessions whose page never connected are dropped after
  :data:`stretchcap.paper.PAGE_UNUSED_SESSION_S`;
- a stop: SIGINT or SIGTERM (main thread only) sets the gate's ``stopped`` from the signal
  handler itself, so that every document still queued is skipped instead of built, and stops
  the loop: a busy server stops within the one document being built.

Bokeh is an optional dependency (the ``design`` extra), imported inside the functions.
"""

from __future__ import annotations

import re
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

from stretchcap import paper
from stretchcap.errors import StretchcapError

__all__ = ["Gate", "check_host", "serve_app"]

_HOST = re.compile(r"[a-z0-9]([a-z0-9-]{0,61}[a-z0-9])?(\.[a-z0-9]([a-z0-9-]{0,61}[a-z0-9])?)*")

_PENDING_S = 60.0  # an admitted page load that built nothing in this long no longer counts


def check_host(text: str) -> str:
    """``text`` as a host name for the allow-list (lower case), or a StretchcapError."""
    host = text.lower()  # exactly a host name: a space is not stripped away
    if len(host) > 253 or not _HOST.fullmatch(host):
        raise StretchcapError(
            f"--allow-host {text!r}: not a host name (letters, digits, '-' and '.', no port)"
        )
    return host


class Gate:
    """Which requests the server answers itself (a refusal) and which go on to Bokeh."""

    def __init__(
        self,
        hosts: Iterable[str] = (),
        max_sessions: int = paper.PAGE_MAX_SESSIONS,
        sessions: Callable[[], int] = lambda: 0,
    ) -> None:
        self.hosts = frozenset(paper.PAGE_HOSTS) | {check_host(h) for h in hosts}
        self.max_sessions = max_sessions
        self.sessions = sessions  # the sessions Bokeh holds (set once the server exists)
        self._pending: deque[float] = deque()  # admitted page loads, document not built yet
        self.stopped: int | None = None  # the signal that stopped the server

    def refusal(self, method: str, host_name: str, path: str) -> tuple[int, str] | None:
        """``(status, text)`` for a request refused here, None for one Bokeh answers."""
        if self.stopped is not None:
            return 503, "stretchcap design: the server is stopping\n"
        if host_name.lower() not in self.hosts:
            return 403, "stretchcap design: this server answers only its own host names\n"
        if method == "GET" and path.rstrip("/") == "":
            now = time.monotonic()
            while self._pending and self._pending[0] < now - _PENDING_S:
                self._pending.popleft()  # a load that never built (closed, or an old session)
            open_now = self.sessions() + len(self._pending)
            if open_now >= self.max_sessions:
                return 503, (
                    f"stretchcap design: busy, {open_now} sessions open (limit "
                    f"{self.max_sessions}); close a tab or try again shortly\n"
                )
            self._pending.append(now)
        return None

    def builder(self, build: Callable[[Any], None]) -> Callable[[Any], None]:
        """``build(doc)`` for a page load the gate admitted (skipped once stopped)."""

        def guarded(doc: Any) -> None:
            if self._pending:
                self._pending.popleft()
            if self.stopped is None:
                build(doc)

        return guarded


def _tornado(gate: Gate, applications: dict[str, Any], **kwargs: Any) -> Any:
    """A BokehTornado whose every request passes ``gate`` first."""
    from bokeh.server.tornado import BokehTornado
    from tornado.web import RequestHandler

    class Refused(RequestHandler):
        def initialize(self, status: int, text: str) -> None:
            self._refusal = (status, text)

        def prepare(self) -> None:
            status, text = self._refusal
            self.set_status(status)
            self.set_header("Content-Type", "text/plain; charset=utf-8")
            self.finish(text)

    class Gated(BokehTornado):
        def find_handler(self, request: Any, **kw: Any) -> Any:
            refused = gate.refusal(request.method, request.host_name, request.path)
            if refused is not None:
                status, text = refused
                return self.get_handler_delegate(request, Refused, {"status": status, "text": text})
            return super().find_handler(request, **kw)

        def log_request(self, handler: Any) -> None:
            if not isinstance(handler, Refused):  # a refusal is an answer, not news
                super().log_request(handler)

    tornado_app = Gated(applications, **kwargs)
    gate.sessions = lambda: len(tornado_app.get_sessions("/"))
    return tornado_app


def _stop_on_signals(gate: Gate, io_loop: Any) -> Callable[[], None]:
    """SIGINT and SIGTERM stop ``io_loop`` (main thread only); returns the undo."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    aio = io_loop.asyncio_loop

    def handler(signum: int, frame: Any) -> None:
        gate.stopped = signum  # at once: the documents still queued are skipped
        aio.call_soon_threadsafe(aio.stop)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}

    def undo() -> None:
        for s, h in old.items():
            signal.signal(s, h)

    return undo


def serve_app(
    build: Callable[[Any], None],
    port: int | None = None,
    ready: Callable[[Any], None] | None = None,
    *,
    allow_hosts: Iterable[str] = (),
    max_sessions: int = paper.PAGE_MAX_SESSIONS,
    unused_session_s: float = paper.PAGE_UNUSED_SESSION_S,
) -> int | None:
    """Serve ``build(doc)`` on http://127.0.0.1:PORT/ behind a :class:`Gate` until stopped.

    ``ready(server)`` is called once it listens (``server.port``, ``server.io_loop``; stop
    it with ``server.io_loop.add_callback(server.io_loop.stop)``). Returns the signal that
    stopped it (SIGINT, SIGTERM) or None."""
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import BaseServer
    from bokeh.server.util import bind_sockets
    from tornado.httpserver import HTTPServer
    from tornado.ioloop import IOLoop

    gate = Gate(allow_hosts, max_sessions)
    sockets, bound = bind_sockets("127.0.0.1", 0 if port is None else int(port))
    life_ms = max(1, round(unused_session_s * 1000))
    tornado_app = _tornado(
        gate,
        {"/": Application(FunctionHandler(gate.builder(build)))},
        extra_websocket_origins=[f"{h}:{bound}" for h in sorted(gate.hosts)],
        unused_session_lifetime_milliseconds=life_ms,
        check_unused_sessions_milliseconds=max(1, min(life_ms, 2000)),
    )
    http = HTTPServer(tornado_app)
    http.add_sockets(sockets)
    io_loop = IOLoop.current()
    server = BaseServer(io_loop, tornado_app, http)
    undo = _stop_on_signals(gate, io_loop)
    try:
        server.start()
        if ready is not None:
            ready(server)
        io_loop.start()
    finally:
        undo()
        server.stop()
    return gate.stopped
