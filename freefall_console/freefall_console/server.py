"""The console's web side (Tornado): the page, its assets, a WebSocket for live data and commands, a JSON API.

Served on 127.0.0.1 only. Every request must name the console itself as its Host (a page on another site that
rebinds a DNS name to 127.0.0.1 is refused), and every WebSocket or command request must come from the
console's own page (Origin ``http://127.0.0.1:PORT`` or ``http://localhost:PORT``): a page from elsewhere can
neither drive the rig nor read it over the socket. Every asset is in the package (no CDN, no network).
"""

from __future__ import annotations

import asyncio
import json
import socket
from pathlib import Path
from typing import Any

import tornado.httpserver
import tornado.ioloop
import tornado.netutil
import tornado.web
import tornado.websocket

from freefall_console.bridge import CommandError, ConsoleBridge, vocabulary

STATIC = Path(__file__).parent / "static"
ADDRESS = "127.0.0.1"
PUSH_PERIOD = 0.1  # s: live data to every open page, 10 Hz
SERVICE_TIMEOUT = 5.0  # s a command request waits for the service it calls


def allowed_hosts(port: int) -> set[str]:
    """The Host (and Origin host) values that name this console."""
    return {f"127.0.0.1:{port}", f"localhost:{port}"}


def origin_allowed(origin: str | None, port: int) -> bool:
    """Whether ``origin`` (an Origin header) is the console's own page."""
    return origin is not None and origin in {f"http://{host}" for host in allowed_hosts(port)}


class _Handler(tornado.web.RequestHandler):
    def initialize(self, console: Console) -> None:
        self.console = console

    def prepare(self) -> None:
        if self.request.host not in allowed_hosts(self.console.port):
            raise tornado.web.HTTPError(403, f"host {self.request.host!r} is not this console")

    def set_default_headers(self) -> None:
        self.set_header("Cache-Control", "no-store")
        self.set_header("X-Content-Type-Options", "nosniff")
        self.set_header("Content-Security-Policy", "default-src 'self'; connect-src 'self'")


class PageHandler(_Handler):
    def get(self) -> None:
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.write((STATIC / "index.html").read_bytes())


class VocabularyHandler(_Handler):
    def get(self) -> None:
        self.write(vocabulary())


class StateHandler(_Handler):
    def get(self) -> None:
        self.write(self.console.bridge.snapshot())


class CommandHandler(_Handler):
    """POST one command (the WebSocket's JSON) from the console's own origin; answers ``{ok, text}`` once the
    command is sent, or once its service answers."""

    async def post(self) -> None:
        if not origin_allowed(self.request.headers.get("Origin"), self.console.port):
            raise tornado.web.HTTPError(403, "Origin is not this console")
        try:
            command = json.loads(self.request.body or b"{}")
        except ValueError:
            raise tornado.web.HTTPError(400, "the body is not JSON") from None
        if not isinstance(command, dict):
            raise tornado.web.HTTPError(400, "a command is a JSON object")
        loop = tornado.ioloop.IOLoop.current()
        answer: asyncio.Future[tuple[bool, str]] = asyncio.get_running_loop().create_future()

        def settle(ok: bool, text: str) -> None:
            if not answer.done():
                answer.set_result((ok, text))

        try:
            self.console.bridge.command(command, lambda ok, text: loop.add_callback(settle, ok, text))
        except CommandError as err:
            self.set_status(400)
            self.write({"ok": False, "text": str(err)})
            return
        try:
            ok, text = await asyncio.wait_for(answer, SERVICE_TIMEOUT)
        except TimeoutError:
            ok, text = False, f"no answer within {SERVICE_TIMEOUT:g} s"
        self.write({"ok": ok, "text": text})


class SocketHandler(tornado.websocket.WebSocketHandler):
    def initialize(self, console: Console) -> None:
        self.console = console

    def check_origin(self, origin: str) -> bool:
        return origin_allowed(origin, self.console.port) and self.request.host in allowed_hosts(self.console.port)

    def open(self, *args: str, **kwargs: str) -> None:
        self.console.sockets.add(self)
        self.write_message({"type": "vocabulary", **vocabulary()})

    def on_close(self) -> None:
        self.console.sockets.discard(self)

    def on_message(self, message: str | bytes) -> None:
        loop = tornado.ioloop.IOLoop.current()
        try:
            command = json.loads(message)
            if not isinstance(command, dict):
                raise CommandError("a command is a JSON object")
            request = command.get("id")

            def reply(ok: bool, text: str) -> None:
                loop.add_callback(self._ack, request, ok, text)

            self.console.bridge.command(command, reply)
        except (ValueError, CommandError) as err:
            self._ack(None, False, str(err))

    def _ack(self, request: Any, ok: bool, text: str) -> None:
        if self.ws_connection is not None:
            self.write_message({"type": "ack", "id": request, "ok": ok, "text": text})


class Console:
    """The web server of one bridge, on 127.0.0.1:``port`` (0: any free port; :attr:`port` is the one bound)."""

    def __init__(self, bridge: ConsoleBridge, port: int = 8080) -> None:
        if not 0 <= port <= 65535:
            raise ValueError(f"port {port}: allowed 0..65535")
        self.bridge = bridge
        self.sockets: set[SocketHandler] = set()
        sockets = tornado.netutil.bind_sockets(port, ADDRESS, family=socket.AF_INET)
        self.port = int(sockets[0].getsockname()[1])
        options = {"console": self}
        app = tornado.web.Application(
            [
                (r"/", PageHandler, options),
                (r"/api/vocabulary", VocabularyHandler, options),
                (r"/api/state", StateHandler, options),
                (r"/api/command", CommandHandler, options),
                (r"/ws", SocketHandler, options),
                (r"/static/(.*)", tornado.web.StaticFileHandler, {"path": str(STATIC)}),
            ],
            websocket_ping_interval=10,
        )
        self.server = tornado.httpserver.HTTPServer(app, xheaders=False)
        self.server.add_sockets(sockets)
        self._push = tornado.ioloop.PeriodicCallback(self._broadcast, PUSH_PERIOD * 1000)
        self._push.start()

    @property
    def url(self) -> str:
        """The page's address."""
        return f"http://{ADDRESS}:{self.port}/"

    def _broadcast(self) -> None:
        if not self.sockets:
            return
        message = json.dumps({"type": "snapshot", **self.bridge.snapshot()})
        for handler in list(self.sockets):
            try:
                handler.write_message(message)
            except tornado.websocket.WebSocketClosedError:
                self.sockets.discard(handler)

    def close(self) -> None:
        """Stop serving and close every page's socket."""
        self._push.stop()
        self.server.stop()
        for handler in list(self.sockets):
            handler.close()
