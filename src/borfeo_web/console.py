"""The console's aiohttp application: two pages, an event stream and the JSON API.

Pages: `/` (the run, live), `/rate` (the rater's page, for a tablet in
front of the robot) and `/compare` (the rater's page of a run that asks which
of two faces looks more <emotion>). All use only the API below, documented in docs/web.md,
so a lab's other tools can drive a run the same way:

    GET  /api/state              the whole picture (run, current trial, trials, best, ...)
    GET  /api/events             server-sent events: `snapshot` first, then `trials` and `live`
    GET  /api/camera.jpg         the newest camera frame
    GET  /api/camera.mjpg        the camera as an MJPEG stream (what the console page shows)
    GET  /api/trials/{i}/image   the frame trial i was scored on
    GET  /report/                the run's HTML report, once written (and its other pages)
    POST /api/runs               {"emotion": "sadness", "n_trials": 30, "seed": 1}: an actionlib goal
    POST /api/runs/cancel        cancel the run, however it was started
    POST /api/expression         {"name": "happiness"}: /borfeo/set_expression
    POST /api/ratings            {"trial": i, "rater": "R1", "ratings": {"sadness": 5}}
    POST /api/comparisons        {"trial": i, "other": j, "rater": "R1", "choice": "trial"}

What the buttons do goes through `Controls` (the web node implements it with
the existing ROS interfaces); nothing here talks to ROS.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
from typing import Optional

from aiohttp import web

from borfeo_ros.run.answer_collector import AnswerRefused
from borfeo_ros.run.comparisons_collector import ComparisonRefused
from borfeo_ros.run.ratings_collector import RatingRefused
from borfeo_ros.run.trial_log import IMAGES

from .comparisons import COMPARISON_STATUS, check_comparison
from .server import ServerError
from .state import ConsoleState, shorten_lists

STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
# A refusal that is the caller's mistake is 400; one that is about the run's state, 409.
RATING_STATUS = {"bad_request": 400, "bad_rater": 400, "unknown_emotion": 400, "emotion_not_asked": 400,
                 "out_of_range": 400, "missing_emotion": 400, "wrong_trial": 409, "duplicate": 409,
                 "late": 409, "not_awaiting": 409}
KEEPALIVE_S = 15.0


class ControlError(Exception):
    """A control that could not be carried out; `status` is the HTTP status to answer."""

    def __init__(self, message: str, status: int = 409):
        super().__init__(message)
        self.status = status


class Controls:
    """What the console's buttons do. Each method blocks (it is run in a worker
    thread), returns a message for the page, or raises ControlError;
    `submit_rating` returns the counted entry or raises RatingRefused, and
    `submit_comparison` (given an answer `check_comparison` has passed) the
    counted entry or raises ComparisonRefused."""

    def start_run(self, emotion: str, n_trials: int, seed: Optional[int]) -> str:
        raise ControlError("this console cannot start runs", 501)

    def cancel_run(self) -> str:
        raise ControlError("this console cannot cancel runs", 501)

    def set_expression(self, name: str) -> str:
        raise ControlError("this console cannot set expressions", 501)

    def submit_rating(self, trial: int, rater: str, ratings: dict) -> dict:
        raise RatingRefused("not_awaiting", "no run awaits ratings")

    def submit_comparison(self, trial: int, other: int, rater: str, choice: str) -> dict:
        raise ComparisonRefused("not_awaiting", "no run awaits comparisons")


class _Client:
    def __init__(self):
        self.wake = asyncio.Event()
        self.sent = 0
        self.generation = None


class EventHub:
    """Wakes every open event stream when the state changes, at most every `interval` s."""

    def __init__(self, interval: float = 0.25):
        self.interval = float(interval)
        self.clients = set()
        self.closing = False
        self._scheduled = False
        self._last = 0.0

    def notify(self, kind: str = "") -> None:
        """Call on the server's loop (WebServer.call_soon from other threads)."""
        if self._scheduled:
            return
        loop = asyncio.get_event_loop()
        self._scheduled = True
        loop.call_at(max(loop.time(), self._last + self.interval), self._wake_all)

    def _wake_all(self):
        self._scheduled = False
        self._last = asyncio.get_event_loop().time()
        for c in list(self.clients):
            c.wake.set()

    def close(self):
        self.closing = True
        for c in list(self.clients):
            c.wake.set()

    @contextlib.contextmanager
    def client(self):
        """A stream's client, woken with the others while the block runs; a connection the
        browser dropped ends the block quietly."""
        client = _Client()
        self.clients.add(client)
        try:
            yield client
        except (ConnectionResetError, ConnectionError):
            pass
        finally:
            self.clients.discard(client)


def _event(name: str, data) -> bytes:
    return ("event: %s\ndata: %s\n\n" % (name, json.dumps(data, separators=(",", ":")))).encode("utf-8")


def error(status: int, message: str, **extra) -> web.Response:
    body = {"error": message}
    body.update(extra)
    return web.json_response(body, status=status)


async def _json_body(request):
    try:
        body = await request.json()
    except (ValueError, UnicodeDecodeError):
        raise web.HTTPBadRequest(text=json.dumps({"error": "the body must be JSON"}),
                                 content_type="application/json")
    if not isinstance(body, dict):
        raise web.HTTPBadRequest(text=json.dumps({"error": "the body must be a JSON object"}),
                                 content_type="application/json")
    return body


HUB = web.AppKey("hub", EventHub)


def _file_within(folder: str, relative: str) -> Optional[str]:
    """`folder/relative` if that is a file inside `folder` (no way out through .. or links)."""
    root = os.path.realpath(folder)
    path = os.path.realpath(os.path.join(root, relative))
    return path if path.startswith(root + os.sep) and os.path.isfile(path) else None


def make_console_app(state: ConsoleState, controls: Controls, hub: Optional[EventHub] = None,
                     emotions=None) -> web.Application:
    """The console as an aiohttp app; `state.on_change` must reach `hub.notify` on its loop
    (see `connect`)."""
    hub = hub or EventHub()
    app = web.Application()
    app[HUB] = hub

    async def run_blocking(fn, *args):
        return await asyncio.get_event_loop().run_in_executor(None, fn, *args)

    pages = {"/rate": "rate.html", "/compare": "compare.html"}

    async def page(request):
        name = pages.get(request.path.rstrip("/"), "console.html")
        return web.FileResponse(os.path.join(STATIC, name), headers={"Cache-Control": "no-cache"})

    async def get_state(request):
        return web.json_response(state.snapshot())

    async def events(request):
        response = web.StreamResponse(headers={"Content-Type": "text/event-stream",
                                               "Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
        await response.prepare(request)
        with hub.client() as client:
            full = True
            while not hub.closing:
                if full:
                    snap = state.snapshot()
                    client.sent, client.generation = len(snap["trials"]), snap["generation"]
                    await response.write(_event("snapshot", snap))
                    full = False
                try:
                    await asyncio.wait_for(client.wake.wait(), KEEPALIVE_S)
                except asyncio.TimeoutError:
                    await response.write(b": keepalive\n\n")
                    continue
                client.wake.clear()
                if hub.closing:
                    break
                live = state.live()
                if live["generation"] != client.generation:
                    full = True
                    continue
                new = state.trials_since(client.sent)
                if new:
                    client.sent += len(new)
                    await response.write(_event("trials", new))
                await response.write(_event("live", live))
        return response

    async def camera(request):
        seq, jpeg = state.camera()
        if jpeg is None:
            return error(404, "no camera frame yet (is /camera/image_raw published?)")
        return web.Response(body=jpeg, content_type="image/jpeg",
                            headers={"Cache-Control": "no-store", "X-Frame-Seq": str(seq)})

    async def camera_stream(request):
        """The camera as MJPEG (multipart/x-mixed-replace): one request for all frames, which an
        <img> shows as they come; a new frame at most once per hub wake-up."""
        boundary = "borfeoframe"
        response = web.StreamResponse(headers={
            "Content-Type": "multipart/x-mixed-replace; boundary=" + boundary, "Cache-Control": "no-store"})
        await response.prepare(request)
        # Each part ends with the start of the next. Chromium shows a part once the next one
        # is complete, so with frames coming at camera_rate the page is one frame behind.
        next_part = ("\r\n--%s\r\nContent-Type: image/jpeg\r\n" % boundary).encode("ascii")
        await response.write(next_part[2:])
        sent = None
        with hub.client() as client:
            while not hub.closing:
                seq, jpeg = state.camera()
                if jpeg is not None and seq != sent:
                    sent = seq
                    await response.write(("Content-Length: %d\r\n\r\n" % len(jpeg)).encode("ascii") + jpeg + next_part)
                try:
                    await asyncio.wait_for(client.wake.wait(), KEEPALIVE_S)
                except asyncio.TimeoutError:
                    pass
                client.wake.clear()
        return response

    async def trial_image(request):
        try:
            index = int(request.match_info["index"])
        except ValueError:
            return error(400, "the trial index must be an integer")
        image, run_dir = state.image_of(index), state.run_dir()
        if image is False:
            return error(404, "no trial %d in this run" % index)
        if not image or not run_dir:
            return error(404, "trial %d has no saved image (yet)" % index)
        path = _file_within(os.path.join(run_dir, IMAGES), os.path.relpath(image, IMAGES))
        if path is None:
            return error(404, "trial %d's image is not in the run directory" % index)
        return web.FileResponse(path, headers={"Cache-Control": "max-age=3600"})

    async def report(request):
        index = state.report_path()
        if not index:
            return error(404, "this run has no report (yet): it is written when the run ends")
        path = _file_within(os.path.dirname(index), request.match_info["page"] or os.path.basename(index))
        if path is None:
            return error(404, "no such page in the run's report")
        return web.FileResponse(path, headers={"Cache-Control": "no-cache"})

    async def start_run(request):
        body = await _json_body(request)
        emotion = body.get("emotion")
        known = emotions or state.live()["emotions"]
        if emotion not in known:
            return error(400, "emotion must be one of %s, got %r" % (", ".join(known), emotion))
        try:
            n_trials = int(body.get("n_trials", 0))
            seed = body.get("seed")
            seed = None if seed in (None, "") else int(seed)
        except (TypeError, ValueError):
            return error(400, "n_trials and seed must be integers")
        if not 1 <= n_trials <= 10000:
            return error(400, "n_trials must be 1..10000, got %d" % n_trials)
        if seed is not None and seed < 0:
            return error(400, "seed must be 0 or more (empty: the node's default)")
        return await _control(controls.start_run, emotion, n_trials, seed, status=202)

    async def cancel_run(request):
        return await _control(controls.cancel_run, status=202)

    async def set_expression(request):
        body = await _json_body(request)
        name = body.get("name")
        if not isinstance(name, str) or not name.strip():
            return error(400, "name must be an expression's name, e.g. \"happiness\"")
        return await _control(controls.set_expression, name.strip())

    async def _control(fn, *args, status=200):
        try:
            message = await run_blocking(fn, *args)
        except ControlError as e:
            return error(e.status, shorten_lists(str(e)))
        return web.json_response({"ok": True, "message": message}, status=status)

    async def _submit(fn, args, statuses, name):
        """Hand a checked submission on; its refusal as a 4xx naming its code, the counted entry as 201."""
        try:
            entry = await run_blocking(fn, *args)
        except AnswerRefused as e:    # RatingRefused, ComparisonRefused
            return error(statuses.get(e.code, 400), e.message, code=e.code)
        except ControlError as e:
            return error(e.status, str(e), code="unavailable")
        return web.json_response({"ok": True, name: entry}, status=201)

    async def post_rating(request):
        body = await _json_body(request)
        unknown = sorted(set(body) - {"trial", "rater", "ratings"})
        if unknown:
            return error(400, "unknown field(s) %s; expected trial, rater, ratings" % ", ".join(unknown),
                         code="bad_request")
        return await _submit(controls.submit_rating, (body.get("trial"), body.get("rater"), body.get("ratings")),
                             RATING_STATUS, "rating")

    async def post_comparison(request):
        body = await _json_body(request)
        try:
            answer = check_comparison(body)
        except ComparisonRefused as e:
            return error(COMPARISON_STATUS[e.code], e.message, code=e.code)
        return await _submit(controls.submit_comparison, answer, COMPARISON_STATUS, "comparison")

    async def on_shutdown(app):
        hub.close()

    app.on_shutdown.append(on_shutdown)
    app.router.add_get("/", page)
    app.router.add_get("/rate", page)
    app.router.add_get("/compare", page)
    app.router.add_static("/static/", STATIC, append_version=False)
    app.router.add_get("/api/state", get_state)
    app.router.add_get("/api/events", events)
    app.router.add_get("/api/camera.jpg", camera)
    app.router.add_get("/api/camera.mjpg", camera_stream)
    app.router.add_get("/api/trials/{index}/image", trial_image)
    app.router.add_get("/report/{page:[^/]*}", report)
    app.router.add_post("/api/runs", start_run)
    app.router.add_post("/api/runs/cancel", cancel_run)
    app.router.add_post("/api/expression", set_expression)
    app.router.add_post("/api/ratings", post_rating)
    app.router.add_post("/api/comparisons", post_comparison)
    return app


def connect(state: ConsoleState, server, hub: EventHub) -> None:
    """Route the state's change notices (from any thread) to the hub on the server's loop."""
    def on_change(kind):
        try:
            server.call_soon(hub.notify, kind)
        except ServerError:
            pass  # not started yet, or stopping: the next page load reads the state anyway
    state.on_change = on_change
