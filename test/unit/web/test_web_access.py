"""borfeo_web.access and borfeo_web.server against a real aiohttp server on loopback."""

import asyncio
import http.cookiejar
import json
import socket
import threading
import time
import urllib.error
import urllib.request

import pytest
from aiohttp import web

from borfeo_web.access import COOKIE_NAME, Access, is_loopback, resolve_access
from borfeo_web.server import ServerError, WebServer


def _app():
    app = web.Application()

    async def hello(request):
        return web.Response(text="hello")

    async def api(request):
        return web.json_response({"ok": True})

    async def stream(request):
        response = web.StreamResponse(headers={"Content-Type": "text/event-stream"})
        await response.prepare(request)
        await response.write(b"data: first\n\n")
        while True:  # until the server stops
            await asyncio.sleep(0.05)

    app.router.add_get("/", hello)
    app.router.add_get("/api/state", api)
    app.router.add_get("/stream", stream)
    return app


def _get(url, opener=None, headers=None):
    request = urllib.request.Request(url, headers=headers or {})
    try:
        with (opener or urllib.request.build_opener()).open(request, timeout=5) as r:
            return r.status, r.read().decode(), dict(r.headers)
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode(), dict(e.headers)


@pytest.fixture
def served():
    servers = []

    def start(host="127.0.0.1", token=None):
        server = WebServer(_app(), resolve_access(host, 0, token)).start()
        servers.append(server)
        return server

    yield start
    for s in servers:
        s.stop()


@pytest.mark.parametrize("host,loop", [("127.0.0.1", True), ("127.5.0.1", True), ("::1", True),
                                       ("localhost", True), ("0.0.0.0", False), ("::", False),
                                       ("192.168.1.20", False), ("robot-laptop", False)])
def test_is_loopback(host, loop):
    assert is_loopback(host) is loop


def test_loopback_needs_no_token_and_a_lan_bind_gets_one_generated():
    assert resolve_access("127.0.0.1", 8080).token is None
    a, b = resolve_access("0.0.0.0", 8080), resolve_access("0.0.0.0", 8080)
    assert a.needs_token and len(a.token) >= 16 and a.token != b.token
    assert a.url().endswith("?token=" + a.token)
    assert resolve_access("0.0.0.0", 8080, token="lab-secret-1").token == "lab-secret-1"
    assert resolve_access("127.0.0.1", 8080, token="").token is None


@pytest.mark.parametrize("kwargs,words", [
    (dict(host=""), "host"), (dict(host=" "), "host"), (dict(host=None), "host"),
    (dict(port=70000), "port"), (dict(port=-1), "port"), (dict(port="80"), "port"),
    (dict(port=True), "port"), (dict(token="short"), "at least"), (dict(token=12345678), "string")])
def test_bad_settings_are_refused_with_the_setting_named(kwargs, words):
    args = dict(host="127.0.0.1", port=8080)
    args.update(kwargs)
    with pytest.raises(ValueError, match=words):
        resolve_access(**args)


def test_loopback_without_token_serves(served):
    server = served()
    status, body, _ = _get(server.local_url("/"))
    assert (status, body) == (200, "hello")
    assert server.url == "http://127.0.0.1:%d/" % server.port


def test_a_token_is_enforced_and_then_kept_in_a_cookie(served):
    server = served(token="lab-secret-1")
    status, body, _ = _get(server.local_url("/"))
    assert status == 401 and "?token=" in body
    status, body, _ = _get(server.local_url("/?token=wrong-token"))
    assert status == 403 and "wrong access token" in body
    status, body, _ = _get(server.local_url("/api/state"))
    assert status == 401 and "needs its access token" in json.loads(body)["error"]

    jar = http.cookiejar.CookieJar()
    browser = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(jar))
    status, body, headers = _get(server.local_url("/?token=lab-secret-1"), opener=browser)
    assert (status, body) == (200, "hello")
    assert "HttpOnly" in headers["Set-Cookie"] and "SameSite=Strict" in headers["Set-Cookie"]
    assert [c.value for c in jar if c.name == COOKIE_NAME] == ["lab-secret-1"]
    status, body, _ = _get(server.local_url("/api/state"), opener=browser)  # the cookie alone
    assert status == 200 and json.loads(body) == {"ok": True}
    status, _, _ = _get(server.local_url("/api/state"),
                        headers={"Authorization": "Bearer lab-secret-1"})
    assert status == 200
    status, body, _ = _get(server.local_url("/"), headers={"Cookie": COOKIE_NAME + "=stale-token"})
    assert status == 403 and "cookie" in body


def test_a_wildcard_bind_is_behind_its_generated_token(served):
    server = served(host="0.0.0.0")
    assert server.access.needs_token
    assert server.url.startswith("http://<this machine's address>:%d/?token=" % server.port)
    assert _get(server.local_url("/"))[0] == 401
    assert _get(server.local_url("/?token=" + server.access.token))[:2] == (200, "hello")


def test_a_taken_port_is_a_clear_error():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        server = WebServer(_app(), Access("127.0.0.1", port, None))
        with pytest.raises(ServerError, match="cannot serve on 127.0.0.1:%d" % port):
            server.start()
        assert not server.running


def test_stop_ends_open_streams_and_frees_the_port():
    server = WebServer(_app(), resolve_access("127.0.0.1", 0), shutdown_timeout=0.5).start()
    port = server.port
    got = []

    def listen():
        try:
            with urllib.request.urlopen(server.local_url("/stream"), timeout=10) as r:
                got.append(r.readline())
                r.read()  # until the server closes it
        except Exception as exc:  # the close may come as a reset
            got.append(exc)

    reader = threading.Thread(target=listen, daemon=True)
    reader.start()
    deadline = time.monotonic() + 5
    while not got and time.monotonic() < deadline:
        time.sleep(0.02)
    assert got and got[0] == b"data: first\n"
    t0 = time.monotonic()
    server.stop()
    assert time.monotonic() - t0 < 5
    reader.join(5)
    assert not reader.is_alive() and not server.running
    with pytest.raises(OSError):
        urllib.request.urlopen("http://127.0.0.1:%d/" % port, timeout=2)
    server.stop()  # twice is harmless


def test_work_is_handed_to_the_loop_from_other_threads(served):
    server = served()
    seen = []
    done = threading.Event()

    def on_loop(value):
        seen.append((value, threading.current_thread().name))
        done.set()

    server.call_soon(on_loop, 7)
    assert done.wait(5) and seen == [(7, "borfeo-web")]

    async def answer():
        return threading.current_thread().name

    assert server.run_coroutine(answer()).result(5) == "borfeo-web"
    server.stop()
    with pytest.raises(ServerError, match="not running"):
        server.call_soon(on_loop, 8)
    # A callback while the server stops: its loop closes after the check that it runs.
    stopped, server._thread = server._thread, threading.current_thread()
    with pytest.raises(ServerError, match="not running"):
        server.call_soon(on_loop, 9)
    server._thread = stopped
    assert seen == [(7, "borfeo-web")]
