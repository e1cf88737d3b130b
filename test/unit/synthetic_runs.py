"""Synthetic optimizer run directories (for the report's tests, docs and demos).

``write_synthetic_run`` writes a folder exactly like the optimizer does
(run.yaml, trials.jsonl, images/, best.yaml) without a robot, a camera or
a scorer: the parameters are drawn in the real parameter space of the robot
file and mapped with ``ParameterSpace.to_values``; the seven scores are a
softmax of a smooth function of the parameters, so a GP fitted to the trials
learns something; the images are tiny PNGs whose colour follows the values
(or, with ``faces``, the simulated face rendered at the trial's values).
No ROS here.
"""

import datetime
import json
import os

import numpy as np
import yaml

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.robot_file import default_robot_file, load_robot
from borfeo_ros.robot.space import ParameterSpace


def _stamp(t0, seconds):
    return (t0 + datetime.timedelta(seconds=seconds)).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def _image(values, size, seed):
    import cv2
    h, w = size
    rng = np.random.default_rng(seed)
    v = np.asarray(values, dtype=float)
    img = np.full((h, w, 3), (int(v[:12].mean()), int(v[12:24].mean()), int(v[24:].mean())), np.uint8)
    img = cv2.add(img, rng.integers(0, 40, size=(h, w, 3), dtype=np.uint8))
    cv2.ellipse(img, (w // 2, h // 2), (w // 3, h // 3 + 2), 0, 0, 360, (200, 200, 220), 1)
    mouth = int(np.clip(v[31] / 255.0 * h / 4, 1, h / 4)) if len(v) > 31 else 2
    cv2.ellipse(img, (w // 2, 2 * h // 3), (w // 8, mouth), 0, 0, 360, (60, 40, 160), -1)
    return img


def synthetic_scores(params, space, emotion, rng, noise=0.05):
    """Seven softmax scores; the target grows smoothly towards a fixed optimum."""
    lo = np.array([b[0] for b in space.bounds], float)
    hi = np.array([b[1] for b in space.bounds], float)
    x = (np.asarray(params, float) - lo) / np.maximum(hi - lo, 1.0)
    target = np.linspace(0.2, 0.8, len(x))[::-1]
    logits = np.zeros(len(EMOTIONS))
    logits[EMOTIONS.index(emotion)] = 5.0 * np.exp(-8.0 * np.mean((x - target) ** 2)) - 1.0
    logits += rng.normal(0.0, noise, size=len(EMOTIONS))
    logits[EMOTIONS.index("neutral")] += 0.5
    p = np.exp(logits - logits.max())
    return p / p.sum()


def write_synthetic_run(root, emotion="sadness", n_trials=30, n_initial=8, seed=0, robot_file=None,
                        failed=(5,), half_written=False, with_best=True, with_prototype=True,
                        image_size=(48, 64), stamp="20261213-040000", robot_file_in_yaml="config/nikola.yaml",
                        scorer=("minixception", "fer-1.0"), top_k=5, min_distance=60.0, confirm=0, confirm_top=None,
                        faces=False, outcome=None):
    """Write a run folder ``<root>/<emotion>_<stamp>``; returns its path.

    Trial 0 is the seed trial labelled ``prototype`` (when ``with_prototype``
    and the expression file has one), then ``n_initial`` random ``initial``
    trials, then ``model`` trials that hill-climb around the best so far.
    Indices in ``failed`` are failed trials (no face, no objective).
    ``half_written`` appends a torn last line as a crash would.
    ``confirm``: the last that many trials re-film the ``confirm_top``
    (default ``confirm``) best poses so far in turn (phase ``confirm``) and
    best.yaml keeps the best re-filmed one, as the optimizer's confirm phase
    does. ``faces``: images of the simulated face (``image_size`` is then the
    renderer's 480x640). ``outcome``: an outcome.yaml with that outcome
    ("done", "failed", ...).
    """
    import cv2

    from borfeo_ros.run.confirm import RULE_CONFIRMED, best_rule_record, choose_confirmed
    from borfeo_ros.run.results import best_record

    robot_file = robot_file or default_robot_file()
    robot = load_robot(robot_file)
    space = ParameterSpace(robot, "symmetric", "signed")
    rng = np.random.default_rng(seed)
    run_dir = os.path.join(str(root), "%s_%s" % (emotion, stamp))
    os.makedirs(os.path.join(run_dir, "images"), exist_ok=True)
    t0 = datetime.datetime.strptime(stamp, "%Y%m%d-%H%M%S")     # the optimizer names a run by its start
    meta = dict(emotion=emotion, robot=dict(name=robot.name, file=robot_file_in_yaml, sha256=robot.sha256),
                space="symmetric", antagonists="signed",
                scorer=dict(backend=scorer[0], version=scorer[1]), seed=int(seed), n_trials=int(n_trials),
                n_initial=int(n_initial), kappa=1.96, initial_point_generator="lhs", objective="target",
                settle=0.5, confirm_top=int(confirm), started=_stamp(t0, 0))
    render = None
    if faces:
        from borfeo_ros.simface import FaceRenderer
        render = FaceRenderer(robot, noise=2.0).render
    with open(os.path.join(run_dir, "run.yaml"), "w") as f:
        yaml.safe_dump(meta, f, sort_keys=False)

    seeds = []
    if with_prototype and emotion != "neutral":
        try:
            from borfeo_ros.robot.expressions import ExpressionLibrary
            expr = os.path.join(os.path.dirname(os.path.abspath(robot_file)), "expressions.yaml")
            lib = ExpressionLibrary(robot, expr if os.path.isfile(expr) else None)
            seeds.append(("prototype", space.from_values(lib.get("prototype_" + emotion))))
        except (KeyError, ValueError, OSError):
            pass

    clock = 0.0
    lines, records = [], []
    best_params, best_obj = None, -np.inf
    refilm = []
    for i in range(n_trials):
        if i >= n_trials - confirm:
            if not refilm:      # the poses to re-film: the best observed ones
                ok_so_far = sorted((r for r in records if r["status"] == "ok"), key=lambda r: -r["objective"])
                refilm = [r["params"] for r in ok_so_far[:confirm_top or confirm]]
            phase, label, params = "confirm", None, list(refilm[(i - (n_trials - confirm)) % len(refilm)])
        elif i < len(seeds):
            phase, label, params = "seed", seeds[i][0], list(seeds[i][1])
        elif i < len(seeds) + n_initial or best_params is None:
            phase, label = "initial", None
            params = [int(rng.integers(lo, hi + 1)) for lo, hi in space.bounds]
        else:
            phase, label = "model", None
            step = max(8.0, 80.0 * (1 - i / float(n_trials)))
            params = [int(np.clip(round(p + rng.normal(0, step)), lo, hi))
                      for p, (lo, hi) in zip(best_params, space.bounds)]
        params = space.repaired(params)
        values = space.to_values(params)
        ok = i not in set(failed)
        scores = synthetic_scores(params, space, emotion, rng) if ok else np.zeros(len(EMOTIONS))
        objective = float(scores[EMOTIONS.index(emotion)]) if ok else None
        if ok and objective > best_obj:
            best_obj, best_params = objective, params
        timings = dict(move=0.8 + 0.1 * rng.random(), settle=0.5, score=0.03 + 0.01 * rng.random(),
                       ask=0.01 if phase != "model" else 0.4 + 0.2 * rng.random(), log=0.002)
        timings["trial"] = timings["move"] + timings["settle"] + timings["score"] + timings["log"]
        timings["tell"] = 0.0 if phase == "seed" else 0.2 + 0.1 * rng.random()
        clock += timings["ask"] + timings["trial"]
        image = None
        if ok:
            image = "images/trial_%04d.png" % i
            picture = render(values, seed=i) if render else _image(values, image_size, seed * 1000 + i)
            assert cv2.imwrite(os.path.join(run_dir, image), picture)
        rec = dict(index=i, phase=phase, emotion=emotion, params=[int(p) for p in params],
                   values=[int(v) for v in values], scores={e: float(s) for e, s in zip(EMOTIONS, scores)},
                   objective=objective, face_found=ok, status="ok" if ok else "failed",
                   failure=None if ok else "no face found", image=image, backend=scorer[0],
                   stamp=_stamp(t0, clock), timings=timings)
        if label:
            rec["seed"] = label
        clock += timings["tell"] + 0.8
        records.append(rec)
        lines.append(json.dumps(rec, sort_keys=True))
    text = "\n".join(lines) + ("\n" if lines else "")
    if half_written:
        text += '{"index": %d, "phase": "model", "params": [1, 2' % n_trials
    with open(os.path.join(run_dir, "trials.jsonl"), "w") as f:
        f.write(text)

    if with_best:
        chosen = None
        refilms = [r for r in records if r["phase"] == "confirm"]
        picked = choose_confirmed(refilms) if refilms else None
        if picked is not None:      # as OptimizationRun.confirmed_best
            params, mean, n = picked
            kept = [r for r in refilms if r["params"] == params and r["status"] == "ok"][-1]
            chosen = (kept, best_rule_record(RULE_CONFIRMED, confirm_top or confirm, mean, n))
        best = best_record(records, emotion, top_k, min_distance, chosen)
        if best is not None:
            with open(os.path.join(run_dir, "best.yaml"), "w") as f:
                yaml.safe_dump(best, f, sort_keys=False, default_flow_style=None)
    if outcome:
        with open(os.path.join(run_dir, "outcome.yaml"), "w") as f:
            yaml.safe_dump(dict(outcome=outcome, message="%d trials" % len(records), trials_done=len(records)), f)
    return run_dir
