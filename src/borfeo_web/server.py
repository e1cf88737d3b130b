"""Run an aiohttp application in a background thread, beside a node's own threads.

A ROS node's main thread belongs to rospy (callbacks, spin); the web server
gets its own thread and asyncio loop. Other threads hand work to that loop
with `call_soon` / `run_coroutine` (thread-safe), never by touching aiohttp
objects directly. `stop()` closes the listening socket, lets the
application's shutdown hooks end long-lived responses (server-sent events),
and joins the thread.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import threading
from typing import Any, Callable, Coroutine, Optional

from aiohttp import web

from .access import Access, access_middleware


class ServerError(RuntimeError):
    """The server could not start (e.g. the port is taken) or is not running."""


class WebServer:
    """An aiohttp `web.Application` served on `access.host`/`access.port`.

    The access middleware is put first, so every route, static file and
    event stream is behind the token when one is needed."""

    def __init__(self, app: web.Application, access: Access, shutdown_timeout: float = 2.0):
        self.app = app
        self.access = access
        self.shutdown_timeout = float(shutdown_timeout)
        app.middlewares.insert(0, access_middleware(access))
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._thread: Optional[threading.Thread] = None
        self._runner: Optional[web.AppRunner] = None
        self._started = threading.Event()
        self._start_error: Optional[BaseException] = None
        self._stop_requested: Optional[asyncio.Event] = None
        self.port: Optional[int] = None

    # -- life cycle ----------------------------------------------------------------------------
    def start(self, timeout: float = 10.0) -> "WebServer":
        """Bind and serve; returns once the socket listens. Raises ServerError."""
        if self._thread is not None:
            raise ServerError("this server was started already")
        self._thread = threading.Thread(target=self._run, name="borfeo-web", daemon=True)
        self._thread.start()
        if not self._started.wait(timeout):
            raise ServerError("the web server did not start within %.0f s" % timeout)
        if self._start_error is not None:
            self._thread.join(timeout)
            raise ServerError("cannot serve on %s:%d: %s" % (self.access.host, self.access.port,
                                                            self._start_error)) from self._start_error
        return self

    def stop(self, timeout: float = 10.0) -> None:
        """Stop serving and join the thread (safe to call twice or before start)."""
        loop, thread = self._loop, self._thread
        if loop is None or thread is None or not thread.is_alive():
            return
        loop.call_soon_threadsafe(self._stop_requested.set)
        thread.join(timeout)
        if thread.is_alive():
            raise ServerError("the web server thread did not end within %.0f s" % timeout)

    def __enter__(self) -> "WebServer":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive() and self._start_error is None

    @property
    def url(self) -> str:
        """The URL to open, with the token when one is needed."""
        return self.access.url(port=self.port)

    def local_url(self, path: str = "/") -> str:
        """A URL this machine can use (loopback for a wildcard bind), without the token."""
        host = self.access.host
        if host in ("0.0.0.0", ""):
            host = "127.0.0.1"
        elif host == "::":
            host = "::1"
        if ":" in host:
            host = "[%s]" % host
        return "http://%s:%d%s" % (host, self.port, path)

    # -- handing work to the server's loop -----------------------------------------------------
    def call_soon(self, fn: Callable[..., Any], *args: Any) -> None:
        """Run `fn(*args)` on the server's loop, from any thread (fire and forget)."""
        if not self.running:
            raise ServerError("the web server is not running")
        try:
            self._loop.call_soon_threadsafe(fn, *args)
        except RuntimeError:    # the loop closed since the check: the server is stopping
            raise ServerError("the web server is not running") from None

    def run_coroutine(self, coro: Coroutine) -> concurrent.futures.Future:
        """Schedule a coroutine on the server's loop from another thread."""
        if not self.running:
            coro.close()
            raise ServerError("the web server is not running")
        return asyncio.run_coroutine_threadsafe(coro, self._loop)

    # -- the thread ----------------------------------------------------------------------------
    def _run(self) -> None:
        loop = asyncio.new_event_loop()
        self._loop = loop
        asyncio.set_event_loop(loop)
        try:
            loop.run_until_complete(self._serve())
        finally:
            try:
                loop.run_until_complete(loop.shutdown_asyncgens())
            finally:
                loop.close()
                self._started.set()  # a failure before start() returned must not hang it

    async def _serve(self) -> None:
        self._stop_requested = asyncio.Event()
        runner = web.AppRunner(self.app, handle_signals=False, access_log=None,
                               shutdown_timeout=self.shutdown_timeout)
        try:
            await runner.setup()
            site = web.TCPSite(runner, self.access.host, self.access.port)
            await site.start()
        except BaseException as exc:  # noqa: B902 - reported to start()'s caller
            self._start_error = exc
            await runner.cleanup()
            self._started.set()
            return
        self._runner = runner
        addresses = runner.addresses  # (host, port, ...) per listening socket
        self.port = addresses[0][1] if addresses else self.access.port
        self._started.set()
        try:
            await self._stop_requested.wait()
        finally:
            await runner.cleanup()
