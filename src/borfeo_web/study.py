"""The rating-study questionnaire in the browser: ``rosrun borfeo rating_study <export dir>``.

No robot and no ROS graph: an aiohttp app on the console's server pieces
(``borfeo_web.server.WebServer`` behind ``borfeo_web.access``: loopback by
default, a token for a LAN bind, so several participants can take part at
once from the lab's tablets).  The page (``static/study/``) shows a consent
page and the instructions, then each participant's faces in their order from
``orders.csv`` with the seven 1..7 scales, and attention checks every
``--attention-every`` faces.  Answers go to disk as they are given
(:mod:`borfeo_web.study_store`), in the files ``analyze_ratings`` reads.

JSON API (every refusal is a 4xx with ``{"error": reason}``):

    GET  /api/study                      title, consent, instructions, emotions, scale labels, faces per participant
    POST /api/start   {participant} or {new: true}   resume that code, or start the next unused one -> progress
    POST /api/answer  {participant, stimulus, kind, ratings: {emotion: 1..7}} -> progress
    GET  /api/progress?participant=P01   -> progress
    GET  /stimulus/<name>                the face image of a stimulus of the manifest

progress = {participant, done, total, finished, next: {kind, stimulus, image,
check, rated, expected} or null}.

``--mode pairwise`` serves the export's ``pairs.csv`` instead
(written from the manifest when the export has none): each page shows two
faces of one target emotion side by side, "which looks more <emotion>?",
left / right / about the same (:mod:`borfeo_web.pair_store`, answers in
``comparisons.csv``). The API is the same but for the answer and the next page:

    POST /api/answer  {participant, position, stimulus_a, stimulus_b, choice: left|right|tie} -> progress

with next = {kind: "pair", position, target, question, stimulus_a, stimulus_b,
image_a, image_b}; a pair answered before or not the next one is refused (409).

A new participant is made only when asked for (``new: true``, the page's
"New participant" after a confirmation); the page keeps the code in the
browser's localStorage under the study's ``study_id``, so a reload continues
the same person.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time

import yaml
from aiohttp import web

from borfeo_ros.analysis.studies.ratings_io import RATING_MAX, RATING_MIN
from borfeo_ros.analysis.studies.stimuli import QUESTION_ADJECTIVES, SCALE_MAX_LABEL, SCALE_MIN_LABEL
from borfeo_ros.emotions import EMOTIONS

from .access import DEFAULT_HOST, resolve_access
from .pair_store import PairStore
from .server import ServerError, WebServer
from .study_store import DEFAULT_ATTENTION_EVERY, Refused, StudyError, StudyStore

STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static", "study")
DEFAULT_PORT = 8090
DEFAULT_TEXT = {
    "title": "How does this face look?",
    "consent": ("You are invited to take part in a study on facial expressions of a robot. You will see photos "
                "of the robot's face and rate, for each photo, how much it shows each of seven emotions. It takes "
                "about {minutes} minutes. Your answers are stored under a code, not your name. You may stop at "
                "any time; with your code you can continue later."),
    "instructions": ("Each page shows one face. For each of the seven words, choose how well it describes the "
                     "face, from {min} = {min_label} to {max} = {max_label}. There are no right or wrong answers: "
                     "go by your first impression. Some pages ask you to choose a given value on one scale: "
                     "please do exactly that."),
}
DEFAULT_PAIR_TEXT = {
    "title": "Comparing faces of a robot",
    "consent": ("You are invited to take part in a study on facial expressions of a robot. You will see two "
                "photos of the robot's face side by side and choose which one shows an emotion more. It takes "
                "about {minutes} minutes. Your answers are stored under a code, not your name. You may stop at "
                "any time; with your code you can continue later."),
    "instructions": ("Each page shows two faces and asks which looks more sad, or afraid, or ... Tap the face "
                     "(or press the left or right arrow key), or \u201cabout the same\u201d (the space bar or "
                     "the down arrow) when you cannot tell them apart. There are no right or wrong answers: go by "
                     "your first impression."),
}
SECONDS_PER_FACE = 20
SECONDS_PER_PAIR = 6


def study_texts(store):
    """Title, consent and instructions: ``<export>/study.yaml`` (keys title, consent, instructions) or defaults."""
    pairwise = getattr(store, "mode", "likert") == "pairwise"
    texts = dict(DEFAULT_PAIR_TEXT if pairwise else DEFAULT_TEXT)
    path = os.path.join(store.export_dir, "study.yaml")
    if os.path.isfile(path):
        with open(path) as f:
            given = yaml.safe_load(f) or {}
        if not isinstance(given, dict):
            raise StudyError("%s: expected a mapping with title, consent, instructions" % path)
        unknown = set(given) - set(texts)
        if unknown:
            raise StudyError("%s: unknown key(s) %s; known: %s" % (path, ", ".join(sorted(unknown)),
                                                                  ", ".join(texts)))
        texts.update({k: str(v) for k, v in given.items()})
    n = max(len(v) for v in store.orders.values())
    per = SECONDS_PER_PAIR if pairwise else SECONDS_PER_FACE
    fmt = dict(minutes=max(1, round(n * per / 60.0)), min=RATING_MIN, max=RATING_MAX,
               min_label=SCALE_MIN_LABEL, max_label=SCALE_MAX_LABEL)
    return {k: v.format(**fmt) for k, v in texts.items()}


def study_id(store):
    """Names this study (its export and responses folders) in the browser's storage: another study served on
    the same address has codes P01... too, for other people. The pairwise study of the same export is
    another study: a browser keeps a code for each."""
    key = "%s\0%s" % (store.export_dir, store.dir)
    if getattr(store, "mode", "likert") == "pairwise":
        key += "\0pairwise"
    return hashlib.sha256(key.encode("utf-8")).hexdigest()[:12]


def _progress_json(p):
    item = p.pop("item")
    nxt = None
    if item is not None and item.kind == "pair":
        nxt = dict(kind="pair", position=item.position, target=item.target, question=QUESTION_ADJECTIVES[item.target],
                   stimulus_a=item.stimulus_a, stimulus_b=item.stimulus_b,
                   image_a="/stimulus/%s" % item.stimulus_a, image_b="/stimulus/%s" % item.stimulus_b)
    elif item is not None:
        nxt = dict(kind=item.kind, stimulus=item.stimulus, image="/stimulus/%s" % item.stimulus, check=item.check,
                   rated=item.rated, expected=item.expected,
                   rated_question=QUESTION_ADJECTIVES.get(item.rated) if item.rated else None)
    p["next"] = nxt
    return p


def _refused(e: Refused):
    return web.json_response({"error": e.message}, status=e.status)


async def _body(request):
    try:
        body = await request.json()
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise Refused(400, "the request body must be JSON") from None
    if not isinstance(body, dict):
        raise Refused(400, "the request body must be a JSON object")
    return body


def make_app(store: StudyStore) -> web.Application:
    """The aiohttp application of one study (the token middleware is added by WebServer)."""
    texts = study_texts(store)
    info = dict(texts, emotions=list(EMOTIONS), adjectives=[QUESTION_ADJECTIVES[e] for e in EMOTIONS],
                scale_min=RATING_MIN, scale_max=RATING_MAX, min_label=SCALE_MIN_LABEL, max_label=SCALE_MAX_LABEL,
                faces=max(len(v) for v in store.orders.values()), attention_every=store.attention_every,
                study_id=study_id(store), mode=getattr(store, "mode", "likert"))

    async def index(request):
        return web.FileResponse(os.path.join(STATIC, "index.html"), headers={"Cache-Control": "no-store"})

    async def api_study(request):
        return web.json_response(info)

    async def api_start(request):
        try:
            body = await _body(request)
            code = body.get("participant")
            if code is not None and not isinstance(code, str):
                raise Refused(400, "participant must be a code such as P01")
            if body.get("new") is True:
                if code:
                    raise Refused(400, "give either a participant code or new: true, not both")
                return web.json_response(_progress_json(store.start_new()))
            return web.json_response(_progress_json(store.start(code)))
        except Refused as e:
            return _refused(e)

    async def api_answer(request):
        try:
            body = await _body(request)
            if info["mode"] == "pairwise":
                for k in ("participant", "position", "stimulus_a", "stimulus_b", "choice"):
                    if k not in body:
                        raise Refused(400, "missing %r in the answer" % k)
                p = store.answer(str(body["participant"]), body["position"], str(body["stimulus_a"]),
                                 str(body["stimulus_b"]), body["choice"])
                return web.json_response(_progress_json(p))
            for k in ("participant", "stimulus", "ratings"):
                if k not in body:
                    raise Refused(400, "missing %r in the answer" % k)
            kind = body.get("kind", "stimulus")
            if kind not in ("stimulus", "attention"):
                raise Refused(400, "kind must be stimulus or attention, got %r" % (kind,))
            # The store writes and fsyncs synchronously: answers are serialized on the server's loop.
            p = store.answer(str(body["participant"]), str(body["stimulus"]), body["ratings"], kind=kind)
            return web.json_response(_progress_json(p))
        except Refused as e:
            return _refused(e)

    async def api_progress(request):
        try:
            return web.json_response(_progress_json(store.progress(request.query.get("participant", ""))))
        except Refused as e:
            return _refused(e)

    async def stimulus(request):
        name = request.match_info["name"]
        r = store.key.get(name)
        if r is None:
            return web.json_response({"error": "no stimulus %r in this study" % name}, status=404)
        return web.FileResponse(os.path.join(store.export_dir, r.image))

    app = web.Application()
    app.router.add_get("/", index)
    app.router.add_get("/api/study", api_study)
    app.router.add_post("/api/start", api_start)
    app.router.add_post("/api/answer", api_answer)
    app.router.add_get("/api/progress", api_progress)
    app.router.add_get("/stimulus/{name}", stimulus)
    app.router.add_static("/static/study/", STATIC)
    return app


def build_parser():
    p = argparse.ArgumentParser(prog="rating_study", description=__doc__.split("\n\n")[0])
    p.add_argument("export", help="the export_stimuli output folder (manifest.csv, orders.csv, stimuli/)")
    p.add_argument("--responses", help="folder of ratings.csv, attention.csv, sessions.csv (default "
                                       "<export>/responses; an earlier study there is continued)")
    p.add_argument("--host", default=DEFAULT_HOST, help="bind address (default %s: this machine only; 0.0.0.0 "
                                                        "for the LAN, which needs the token)" % DEFAULT_HOST)
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help="port (default %d)" % DEFAULT_PORT)
    p.add_argument("--token", default=None, help="access token (default: generated for a non-loopback bind)")
    p.add_argument("--attention-every", type=int, default=DEFAULT_ATTENTION_EVERY,
                   help="an attention check after every N faces (default %d; 0: none)" % DEFAULT_ATTENTION_EVERY)
    p.add_argument("--seed", type=int, default=0, help="seed of the attention checks' scales and values")
    p.add_argument("--mode", choices=("likert", "pairwise"), default="likert",
                   help="likert: seven 1..7 scales per face (default); pairwise: two faces of one emotion side by "
                        "side, which looks more <emotion>? (the export's pairs.csv, written if it has none)")
    p.add_argument("--pairs-per-emotion", type=int, default=None,
                   help="pairwise, when pairs.csv is written here: pairs per emotion and participant "
                        "(default every pair of the emotion's stimuli)")
    p.add_argument("--jspsych", metavar="DIR", help="instead of serving: write the study as a jsPsych 7 timeline "
                                                    "(timeline.js, index.html, stimuli/) into DIR")
    p.add_argument("--from-jspsych", metavar="JSON", nargs="+",
                   help="instead of serving: turn jsPsych data files into <responses>/ratings.csv")
    return p


def _offline(args):
    """--jspsych / --from-jspsych; returns the exit status."""
    from borfeo_ros.analysis.studies import jspsych
    from borfeo_ros.analysis.studies.ratings_io import RatingsFileError
    try:
        if args.jspsych:
            paths = jspsych.write_jspsych(args.export, args.jspsych)
            print("jsPsych study -> %s (copy jsPsych 7's dist files into %s/jspsych/)"
                  % (", ".join(paths), args.jspsych))
            return 0
        manifest = os.path.join(args.export, "manifest.csv")
        import pandas as pd
        table = pd.concat([jspsych.ratings_from_jspsych(f, manifest) for f in args.from_jspsych])
        out_dir = args.responses or os.path.join(args.export, "responses")
        out = os.path.join(out_dir, "ratings.csv")
        if os.path.exists(out):
            print("error: %s exists; give another --responses folder" % out, file=sys.stderr)
            return 2
        os.makedirs(out_dir, exist_ok=True)
        table.to_csv(out, index=False)
        print("%d ratings of %d participants -> %s" % (len(table), table["participant"].nunique(), out))
        return 0
    except (RatingsFileError, OSError, ValueError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2


def main(argv=None):
    """``rating_study`` command line: serve until interrupted; returns the exit status (2: unusable input)."""
    args = build_parser().parse_args(argv)
    if args.mode == "pairwise" and (args.jspsych or args.from_jspsych):
        print("error: --jspsych and --from-jspsych are for the Likert study; a pairwise study is served by "
              "rating_study --mode pairwise", file=sys.stderr)
        return 2
    if args.jspsych or args.from_jspsych:
        return _offline(args)
    try:
        if args.mode == "pairwise":
            from borfeo_ros.analysis.studies.pair_study import write_pair_design
            from borfeo_ros.analysis.studies.ratings_io import RatingsFileError
            try:
                write_pair_design(args.export, pairs_per_group=args.pairs_per_emotion)
            except (RatingsFileError, OSError) as e:
                raise StudyError(str(e)) from None
            store = PairStore(args.export, args.responses)
        else:
            store = StudyStore(args.export, args.responses, attention_every=args.attention_every, seed=args.seed)
        access = resolve_access(args.host, args.port, args.token)
        server = WebServer(make_app(store), access).start()
    except (StudyError, ValueError, ServerError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    n = len(store.orders)
    unit = "pairs" if args.mode == "pairwise" else "faces"
    print("rating study of %s: %d participants, %d %s each; answers in %s"
          % (store.export_dir, n, max(len(v) for v in store.orders.values()), unit, store.dir))
    if args.mode == "pairwise":
        print("analyse with: analyze_ratings %s --mode pairwise -m %s -o <folder> [--likert <ratings.csv>]"
              % (store.ratings_path, os.path.join(store.export_dir, "manifest.csv")))
    else:
        print("analyse with: analyze_ratings %s -m %s -o <folder> [--on-incomplete drop]"
              % (store.ratings_path, os.path.join(store.export_dir, "manifest.csv")))
    print("open %s" % server.url, flush=True)
    try:
        while server.running:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0
