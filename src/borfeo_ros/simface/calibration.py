"""Fit the actuator -> AU gains and response curve to AUs measured on the robot.

Data: poses (all actuator values) with OpenFace AU intensities (0-5)
measured on the real robot (for Nikola: 14 "checker" poses). The model is
the one the simulated face uses (`actuation.py`): per-term gain, shared
dead zone and saturation, per-side combination; the measurement is of the
whole face, so the prediction is the mean of the two sides. OpenFace reads
some AUs on a neutral face (its baseline, e.g. AU14 1.8 on Nikola's
standard pose), so each AU gets an intercept that is fitted too and then
dropped: the renderer shows only what the actuators add.

Least squares (scipy, soft-L1 loss against outliers, a weak ridge prior
pulling gains towards the face file's prior) with bounds. Mirror pairs share
a gain (one fit for both sides). AUs with no actuator (e.g. AU17, AU23) are
reported as unexplained; axes whose AU is not measured (AU16, AU18) keep
their prior. Leave-one-pose-out predictions give an honest error estimate.

The face file's `calibration_setup` says which file, which measured column
stands for which robot AU (`measured_as`), which extra couplings to try,
and the prior. Results go below the marker line of the face file.
"""

import argparse
import csv
import datetime
import os
import sys

import numpy as np
import yaml
from scipy.optimize import least_squares

from ..robot.robot_file import load_robot, package_dir
from .actuation import ActuationModel
from .config import default_face_file, load_face_config, resolve_path
from .mesh_model import canonical_au

MARKER = "# ---- calibrated by scripts/calibrate_face: everything below this line is rewritten ----"


def load_poses(path, n_axes):
    """(names, values (n, n_axes), {AU column: (n,) intensities 0-5})."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError("%s: no rows" % path)
    axis_cols = ["x%d" % (i + 1) for i in range(n_axes)]
    missing = [c for c in axis_cols if c not in rows[0]]
    if missing:
        raise ValueError("%s: missing axis columns %s" % (path, ", ".join(missing)))
    au_cols = [c for c in rows[0] if c.upper().startswith("AU")]
    names = [r.get("pose", str(i)) for i, r in enumerate(rows)]
    values = np.array([[float(r[c]) for c in axis_cols] for r in rows])
    measured = {c: np.array([float(r[c]) for r in rows]) for c in au_cols}
    return names, values, measured


class Problem:
    """The parameter layout: gain groups, response, intercepts."""

    def __init__(self, robot, setup, base_actuation):
        self.robot = robot
        couplings = {}
        for c in setup.get("couplings") or []:
            couplings.setdefault(int(c["axis"]), {})[str(c["au"])] = float(c.get("prior", 0.0))
        gains_cfg = {}
        prior = float(setup.get("prior_gain", 0.5))
        for axis in robot.axes:
            entry = {}
            if axis.au:
                entry[axis.au] = prior
            if axis.au_below_neutral:
                entry[axis.au_below_neutral] = prior
            entry.update(couplings.get(axis.id, {}))
            if entry:
                gains_cfg[axis.id] = entry
        cfg = dict(base_actuation)
        cfg["gains"] = gains_cfg
        self.model = ActuationModel(robot, cfg)
        self.prior = np.array([gains_cfg[t.axis_id][t.au] for t in self.model.terms])
        # Mirror pairs share one gain.
        root = {a.id: a.id for a in robot.axes}
        for left, right in robot.mirrors:
            root[right] = left
        keys, group = [], []
        for t in self.model.terms:
            k = (root[t.axis_id], t.direction, t.au)
            if k not in keys:
                keys.append(k)
            group.append(keys.index(k))
        self.group_keys = keys
        self.group = np.array(group)
        self.group_prior = np.array([self.prior[self.group == g][0] for g in range(len(keys))])

    def gains(self, group_gains):
        """The gain of each term, from the gain of each group."""
        return np.asarray(group_gains)[self.group]

    def predict(self, values, group_gains, dead_zone, saturation):
        """(n, n_aus) face-level intensities (mean of both sides), 0..1."""
        act = self.model.term_activations(values, self.gains(group_gains), dead_zone, saturation)
        return 0.5 * (self.model.combine(act, "L") + self.model.combine(act, "R"))


def _targets(problem, measured, measured_as):
    """Robot AU -> measured column, for robot AUs that were measured."""
    cols = {canonical_au(c): c for c in measured}
    out = {}
    for au in problem.model.aus:
        col = measured_as.get(au) or measured_as.get(canonical_au(au))
        col = cols.get(canonical_au(col)) if col else cols.get(canonical_au(au))
        if col is not None:
            out[au] = col
    return out


def min_gain(setup, axis, au):
    """Lower bound of a gain: `min_gain` (a number, or {AU: number, default:
    number}) for the axis' own AUs, 0 for couplings."""
    if au not in (axis.au, axis.au_below_neutral):
        return 0.0
    spec = setup.get("min_gain", 0.0)
    if isinstance(spec, dict):
        return float(spec.get(au, spec.get("default", 0.0)))
    return float(spec)


def fit(robot, values, measured, setup, base_actuation, exclude=()):
    """Fit gains, dead zone, saturation and intercepts; returns a dict."""
    problem = Problem(robot, setup, base_actuation)
    targets = _targets(problem, measured, setup.get("measured_as") or {})
    if not targets:
        raise ValueError("no measured AU matches an AU of the robot file")
    aus = list(targets)
    au_idx = [problem.model.aus.index(a) for a in aus]
    keep = np.array([i not in exclude for i in range(len(values))])
    y = np.column_stack([measured[targets[a]] for a in aus]) / 5.0
    n_g = len(problem.group_keys)
    # MAP: residuals in units of the measurement noise, the prior in units of its sd.
    noise_sd = float(setup.get("noise_sd", 0.1))
    prior_sd = float(setup.get("prior_sd", 0.15))
    ridge = noise_sd / prior_sd
    fit_response = bool(setup.get("fit_response", True))
    dz0 = problem.model.dead_zone
    sat0 = problem.model.saturation

    def unpack(p):
        g = p[:n_g]
        dz, sat = (p[n_g], p[n_g + 1]) if fit_response else (dz0, sat0)
        b = p[-len(aus):]
        return g, dz, sat, b

    def residuals(p):
        g, dz, sat, b = unpack(p)
        pred = problem.predict(values[keep], g, dz, sat)[:, au_idx] + b
        r = (pred - y[keep]).ravel()
        return np.concatenate([r, ridge * (g - problem.group_prior)])

    lo = [min_gain(setup, problem.robot.axis(k[0]), k[2]) for k in problem.group_keys]
    p0 = list(np.maximum(problem.group_prior, lo))
    hi = [float(setup.get("max_gain", 1.0))] * n_g
    if fit_response:
        p0 += [dz0, sat0]
        lo += [0.0, 0.5]
        hi += [0.4, 1.0]
    b0 = np.clip(np.median(y[keep], axis=0), 0, 1)
    p0 += list(b0)
    lo += [0.0] * len(aus)
    hi += [1.0] * len(aus)
    res = least_squares(residuals, np.clip(p0, lo, hi), bounds=(lo, hi), loss="soft_l1",
                        f_scale=float(setup.get("f_scale", 0.1)))
    g, dz, sat, b = unpack(res.x)
    pred = problem.predict(values, g, dz, sat)[:, au_idx] + b
    return {"problem": problem, "aus": aus, "targets": targets, "group_gains": g,
            "dead_zone": float(dz), "saturation": float(sat), "intercepts": b,
            "pred": pred, "y": y, "success": bool(res.success)}


def _r2(pred, y):
    """1 - SS_res / SS_tot, deviations taken from each column's own mean (so
    fitting the per-AU OpenFace baselines earns nothing)."""
    y2 = y.reshape(len(y), -1)
    ss = ((y2 - y2.mean(axis=0)) ** 2).sum()
    return float(1.0 - ((pred.reshape(y2.shape) - y2) ** 2).sum() / ss) if ss > 0 else float("nan")


def evaluate(robot, values, measured, setup, base_actuation, names):
    """The full fit plus leave-one-pose-out predictions and statistics."""
    full = fit(robot, values, measured, setup, base_actuation)
    y, pred = full["y"], full["pred"]
    loo = np.zeros_like(pred)
    for i in range(len(values)):
        r = fit(robot, values, measured, setup, base_actuation, exclude=(i,))
        loo[i] = r["pred"][i]
    # Baseline: each AU at its mean over poses (what R^2 compares against).
    stats = {"r2_fit": _r2(pred, y), "r2_loo": _r2(loo, y),
             "rmse_fit": float(np.sqrt(((pred - y) ** 2).mean()) * 5.0),
             "rmse_loo": float(np.sqrt(((loo - y) ** 2).mean()) * 5.0),
             "rmse_mean_only": float(np.sqrt(((y - y.mean(axis=0)) ** 2).mean()) * 5.0)}
    per_au = {}
    for k, au in enumerate(full["aus"]):
        per_au[au] = {"measured_as": full["targets"][au],
                      "r2_fit": _r2(pred[:, k], y[:, k]), "r2_loo": _r2(loo[:, k], y[:, k]),
                      "rmse_fit": float(np.sqrt(((pred[:, k] - y[:, k]) ** 2).mean()) * 5.0),
                      "rmse_loo": float(np.sqrt(((loo[:, k] - y[:, k]) ** 2).mean()) * 5.0),
                      "baseline": float(full["intercepts"][k] * 5.0),
                      "range": float((y[:, k].max() - y[:, k].min()) * 5.0)}
    used = set(full["targets"].values())
    unexplained = sorted(c for c in measured if c not in used)
    per_pose = {n: float(np.sqrt(((loo[i] - y[i]) ** 2).mean()) * 5.0) for i, n in enumerate(names)}
    full.update(stats=stats, per_au=per_au, unexplained=unexplained, loo=loo, per_pose=per_pose)
    return full


def gains_for_file(result):
    """{axis id: {AU: gain}} for every term (mirrors get their partner's gain)."""
    problem = result["problem"]
    gains = problem.gains(result["group_gains"])
    out = {}
    for t, g in zip(problem.model.terms, gains):
        out.setdefault(t.axis_id, {})[t.au] = round(float(g), 4)
    return out


def report(result, names):
    """The fit as text: R^2 and RMSE (fit and leave-one-pose-out), the response, the per-AU figures and the gains."""
    s = result["stats"]
    lines = ["Calibration of the actuator -> AU model (OpenFace intensities 0-5)",
             "  poses: %d, fitted AUs: %d, parameters: %d gains + dead zone + saturation + %d intercepts"
             % (len(names), len(result["aus"]), len(result["group_gains"]), len(result["aus"])),
             "  response: dead zone %.3f, saturation %.3f (fraction of travel)"
             % (result["dead_zone"], result["saturation"]),
             "  R^2 (within AU) fit %.3f, leave-one-pose-out %.3f; RMSE fit %.3f, LOO %.3f,"
             " per-AU mean only %.3f (0-5 scale)"
             % (s["r2_fit"], s["r2_loo"], s["rmse_fit"], s["rmse_loo"], s["rmse_mean_only"]),
             "",
             "  %-6s %-6s %8s %8s %8s %8s %9s %7s"
             % ("AU", "column", "R2 fit", "R2 LOO", "RMSE", "RMSE LOO", "baseline", "range")]
    for au, st in result["per_au"].items():
        lines.append("  %-6s %-6s %8.2f %8.2f %8.2f %8.2f %9.2f %7.2f"
                     % (au, st["measured_as"], st["r2_fit"], st["r2_loo"], st["rmse_fit"],
                        st["rmse_loo"], st["baseline"], st["range"]))
    lines += ["", "  measured but no actuator drives them: %s" % ", ".join(result["unexplained"]),
              "", "  gains (axis: AU gain; mirrors share):"]
    for axis_id, d in sorted(gains_for_file(result).items()):
        lines.append("    x%-3d %s" % (axis_id, ", ".join("%s %.3f" % kv for kv in d.items())))
    lines += ["", "  leave-one-out RMSE per pose: " + ", ".join("%s %.2f" % kv for kv in result["per_pose"].items())]
    return "\n".join(lines)


def write_results(face_file, result, data_path):
    """Rewrite the face file below the marker with the fitted values."""
    with open(face_file) as f:
        text = f.read()
    head = text.split(MARKER)[0].rstrip() + "\n\n"
    s = result["stats"]
    calib = {
        "fitted": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "data": os.path.relpath(data_path, package_dir()) if data_path.startswith(package_dir()) else data_path,
        "n_poses": int(len(result["y"])),
        "r2_fit": round(s["r2_fit"], 3), "r2_leave_one_out": round(s["r2_loo"], 3),
        "rmse_fit": round(s["rmse_fit"], 3), "rmse_leave_one_out": round(s["rmse_loo"], 3),
        "rmse_mean_only": round(s["rmse_mean_only"], 3),
        "openface_baseline": {au: round(st["baseline"], 2) for au, st in result["per_au"].items()},
        "per_au_r2_leave_one_out": {au: round(st["r2_loo"], 2) for au, st in result["per_au"].items()},
        "unexplained": result["unexplained"],
    }
    body = {"actuation": {"response": {"dead_zone": round(result["dead_zone"], 4),
                                       "saturation": round(result["saturation"], 4)},
                          "gains": gains_for_file(result)},
            "calibration": calib}
    with open(face_file, "w") as f:
        f.write(head + MARKER + "\n")
        yaml.safe_dump(body, f, sort_keys=False, default_flow_style=None, width=100)


def main(argv=None):
    """`calibrate_face`: fit the face file's gains to the measured poses, print the report; --write stores it."""
    parser = argparse.ArgumentParser(prog="calibrate_face", description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default=os.path.join(package_dir(), "config", "nikola.yaml"))
    parser.add_argument("--face", default=None, help="face file (default config/<robot>_face.yaml)")
    parser.add_argument("--data", default=None, help="pose CSV (default: the face file's calibration_setup.data)")
    parser.add_argument("--write", action="store_true", help="store the fit in the face file")
    args = parser.parse_args(argv)
    robot = load_robot(args.robot)
    face_file = args.face or default_face_file(robot)
    cfg = load_face_config(face_file, robot)
    setup = cfg.get("calibration_setup") or {}
    data = args.data or setup.get("data")
    if not data:
        print("calibrate_face: no data file (give --data or calibration_setup.data)", file=sys.stderr)
        return 2
    data = resolve_path(data, cfg["_base_dir"])
    names, values, measured = load_poses(data, robot.n_axes)
    base = {"response": dict(cfg["actuation"]["response"])}
    result = evaluate(robot, values, measured, setup, base, names)
    print(report(result, names))
    if args.write:
        write_results(face_file, result, data)
        print("\nwrote %s" % face_file)
    return 0
