"""A self-model of the face: pose -> the seven scores, from every compatible earlier trial.

Every trial a run films is scored on all seven emotions (trials.jsonl keeps
them), so the trials of all earlier runs on one face, camera and scorer
(the rules of prior_runs: robot file sha256, space, antagonists, scorer
backend and version, face lock) describe one function: pose -> seven
scores. The self-model is a Gaussian process of that function, fitted once,
that says per emotion how high a score the face can reach and how sure it
is, before any robot time is spent on a search (`rosrun borfeo self_model`).

The model: the pose normalized to [0, 1] per parameter; each score on the
logit scale (objective_warp, as the run's GP sees an objective), each
output standardized; one Matern 5/2 kernel with a length scale per
parameter, an amplitude and a noise level, shared by the seven outputs (the
face is one face: what changes one score changes others). The shared
hyperparameters maximize the sum of the seven outputs' log marginal
likelihoods, computed here with its gradient in one pass (sklearn's own
optimizer takes 5-30 s for 1,000 trials; this takes well under one), on at
most HYPER_TRIALS of the trials; the posterior then uses every trial
(sklearn's GaussianProcessRegressor with the kernel fixed, y of shape (n, 7)).

Saved without pickle: the training data and the kernel's log
hyperparameters in an npz, and a YAML of what it was fitted on; `load`
refits the posterior with the hyperparameters fixed, so its predictions are
the saved model's.
"""

from __future__ import annotations

import datetime
import math
import os
from typing import Dict, List, Optional, Sequence

import numpy as np
import yaml
from scipy.linalg import cho_solve
from scipy.optimize import minimize
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

from ..emotions import EMOTIONS
from .objective_warp import ObjectiveWarp
from .prior_runs import load_prior_trials, mismatches
from .trial_log import RUN

# The hyperparameters are fitted on at most this many trials (a fixed random subset
# beyond): the cost grows with its cube, the posterior uses every trial anyway.
HYPER_TRIALS = 300
# Bounds of the log hyperparameters: amplitude and noise of the standardized
# outputs, length scales of the normalized pose.
AMPLITUDE_BOUNDS = (0.05, 20.0)
LENGTH_BOUNDS = (0.05, 20.0)
NOISE_BOUNDS = (1e-4, 1.0)
JITTER = 1e-10              # sklearn's default alpha, so both compute the same posterior
Z90 = 1.6448536269514722    # the 95th percentile of the standard normal: a central 90% interval
NPZ, META = "self_model.npz", "self_model.yaml"
SQRT5 = math.sqrt(5.0)


class SelfModelError(ValueError):
    """No model can be made or loaded; the message says why."""


# ---- the trials ------------------------------------------------------------------------------
class TrainingSet:
    """Every compatible trial: poses (n, d) ints, their seven scores (n, 7), per run a note."""

    def __init__(self, params, scores, runs, skipped):
        self.params = np.asarray(params, dtype=np.int64).reshape(len(params), space_dims(params))
        self.scores = np.asarray(scores, dtype=float).reshape(len(scores), len(EMOTIONS))
        self.runs = runs            # [{"dir", "used", "emotion"?, ...}] of the runs used
        self.skipped = skipped      # [{"dir", "skipped"}] of the runs not used, with why

    def __len__(self):
        return len(self.params)


def space_dims(params):
    """The number of parameters of the poses `params` (0 for none)."""
    return len(params[0]) if len(params) else 0


def run_dirs_under(runs_root: str) -> List[str]:
    """Every run directory (one with a run.yaml) one level under `runs_root`, by name."""
    if not os.path.isdir(runs_root):
        return []
    out = []
    for name in sorted(os.listdir(runs_root)):
        d = os.path.join(runs_root, name)
        if os.path.isfile(os.path.join(d, RUN)):
            out.append(d)
    return out


def collect(run_dirs: Sequence[str], robot_sha256: str, space, settings: dict) -> TrainingSet:
    """The ok trials of the compatible runs among `run_dirs` with their logged scores.

    ``settings`` as prior_runs.mismatches takes them (space, antagonists,
    face_lock, scorer); runs that do not match are skipped with why."""
    settings = dict(settings, objective="target")     # the scores themselves: any emotion's trials count
    prior = load_prior_trials(run_dirs, EMOTIONS[0], robot_sha256, space, settings, strict=False)
    used = [r for r in prior.runs if "skipped" not in r]
    skipped = [r for r in prior.runs if "skipped" in r]
    return TrainingSet(prior.xs, prior.scores, used, skipped)


# ---- the shared kernel's likelihood ----------------------------------------------------------
def _squared_differences(x):
    """(n, n, d): per parameter, the squared difference of every pair of normalized poses."""
    return (x[:, None, :] - x[None, :, :]) ** 2


def neg_log_marginal_likelihood(theta, d2, z):
    """(-log marginal likelihood, its gradient) of standardized outputs `z` (n, p) for the
    log hyperparameters theta = [log amplitude, log length scales (d), log noise], all p
    outputs sharing the kernel: the sum of their likelihoods."""
    n, p = z.shape
    amp, ls, noise = math.exp(theta[0]), np.exp(theta[1:-1]), math.exp(theta[-1])
    r2 = d2 @ (1.0 / ls ** 2)
    sr = SQRT5 * np.sqrt(r2)
    e = np.exp(-sr)
    k0 = (1.0 + sr + (5.0 / 3.0) * r2) * e
    k = amp * k0
    k[np.diag_indices(n)] += noise + JITTER
    try:
        chol = np.linalg.cholesky(k)
    except np.linalg.LinAlgError:
        return 1e25, np.zeros_like(theta)
    a = cho_solve((chol, True), z)
    lml = -0.5 * float(np.sum(z * a)) - p * float(np.sum(np.log(np.diag(chol)))) - 0.5 * n * p * math.log(2 * math.pi)
    w = a @ a.T - p * cho_solve((chol, True), np.eye(n))
    grad = np.empty_like(theta)
    grad[0] = 0.5 * float(np.sum(w * k0)) * amp
    g = w * (amp * (5.0 / 3.0) * (1.0 + sr) * e)
    grad[1:-1] = 0.5 * np.tensordot(g, d2, axes=([0, 1], [0, 1])) / ls ** 2
    grad[-1] = 0.5 * noise * float(np.trace(w))
    return -lml, -grad


def fit_hyperparameters(x, z, seed=0, max_trials=HYPER_TRIALS):
    """The log hyperparameters [amplitude, length scales, noise] that maximize the shared
    likelihood of `z` (standardized, (n, p)) at normalized poses `x` (n, d): L-BFGS-B from
    two starts, on at most `max_trials` of the trials."""
    n, d = x.shape
    if n > max_trials:
        pick = np.sort(np.random.default_rng(seed).choice(n, max_trials, replace=False))
        x, z = x[pick], z[pick]
    d2 = _squared_differences(x)
    bounds = ([tuple(np.log(AMPLITUDE_BOUNDS))] + [tuple(np.log(LENGTH_BOUNDS))] * d
              + [tuple(np.log(NOISE_BOUNDS))])
    best = None
    for length in (0.5 * math.sqrt(d), 0.25 * math.sqrt(d)):
        start = np.log(np.r_[1.0, np.full(d, length), 0.1])
        r = minimize(neg_log_marginal_likelihood, start, args=(d2, z), jac=True, method="L-BFGS-B",
                     bounds=bounds, options={"maxiter": 200})
        if best is None or r.fun < best.fun:
            best = r
    return np.asarray(best.x, dtype=float)


def sklearn_kernel(theta):
    """The sklearn kernel of log hyperparameters `theta` (its `.theta` is `theta`)."""
    amp, ls, noise = math.exp(theta[0]), np.exp(np.asarray(theta[1:-1], dtype=float)), math.exp(theta[-1])
    return (ConstantKernel(amp, AMPLITUDE_BOUNDS) * Matern(ls, LENGTH_BOUNDS, nu=2.5)
            + WhiteKernel(noise, NOISE_BOUNDS))


# ---- the model -------------------------------------------------------------------------------
class SelfModel:
    """pose -> seven scores. ``params`` (n, d) and ``scores`` (n, 7) are the trials,
    ``bounds`` (d, 2) the space's, ``theta`` the kernel's log hyperparameters (None:
    fit them), ``meta`` what it was fitted on (the YAML)."""

    def __init__(self, params, scores, bounds, theta=None, meta=None, seed=0):
        self.params = np.asarray(params, dtype=np.int64)
        self.scores = np.asarray(scores, dtype=float)
        self.bounds = np.asarray(bounds, dtype=np.int64).reshape(-1, 2)
        if self.params.ndim != 2 or len(self.params) == 0 or self.params.shape[1] != len(self.bounds):
            raise SelfModelError("a self-model needs trials of %d parameters, got shape %s"
                                 % (len(self.bounds), self.params.shape))
        if self.scores.shape != (len(self.params), len(EMOTIONS)):
            raise SelfModelError("expected %d x %d scores, got shape %s"
                                 % (len(self.params), len(EMOTIONS), self.scores.shape))
        self.warp = ObjectiveWarp("logit", 0.0, 1.0)
        self.meta = dict(meta or {})
        x, z = self.normalize(self.params), self.warped(self.scores)
        if theta is None:
            mean, std = z.mean(axis=0), z.std(axis=0)
            std[std == 0] = 1.0           # as sklearn's normalize_y
            theta = fit_hyperparameters(x, (z - mean) / std, seed=seed)
        self.theta = np.asarray(theta, dtype=float)
        if self.theta.shape != (len(self.bounds) + 2,):
            raise SelfModelError("expected %d hyperparameters, got %d" % (len(self.bounds) + 2, self.theta.size))
        self.gp = GaussianProcessRegressor(sklearn_kernel(self.theta), alpha=JITTER, optimizer=None,
                                           normalize_y=True).fit(x, z)

    @classmethod
    def fit(cls, training: TrainingSet, space, meta=None, seed=0):
        """The model of a TrainingSet over `space` (its bounds)."""
        if not len(training):
            raise SelfModelError("no compatible trials to fit a self-model on")
        return cls(training.params, training.scores, space.bounds, meta=meta, seed=seed)

    # ---- scales -------------------------------------------------------------------------------
    def normalize(self, params):
        """Poses (m, d) on [0, 1] per parameter."""
        lo, hi = self.bounds[:, 0].astype(float), self.bounds[:, 1].astype(float)
        return (np.asarray(params, dtype=float) - lo) / np.maximum(hi - lo, 1.0)

    def denormalize(self, x):
        """Normalized poses back to the nearest integer poses of the space."""
        lo, hi = self.bounds[:, 0].astype(float), self.bounds[:, 1].astype(float)
        v = np.rint(lo + np.clip(x, 0.0, 1.0) * (hi - lo))
        return np.clip(v, lo, hi).astype(np.int64)

    def warped(self, scores):
        """Scores (m, 7) on the logit scale the GP models."""
        s = np.clip(np.asarray(scores, dtype=float), self.warp.eps, 1.0 - self.warp.eps)
        return np.log(s / (1.0 - s))

    # ---- predictions --------------------------------------------------------------------------
    def predict_latent(self, params, return_std=False, normalized=False):
        """The posterior mean (m, 7) of the warped scores at poses `params` (and its sd: the
        score of one trial there, frame noise included)."""
        x = np.asarray(params, dtype=float) if normalized else self.normalize(params)
        x = np.atleast_2d(x)
        if return_std:
            mu, sd = self.gp.predict(x, return_std=True)
            return mu.reshape(len(x), -1), sd.reshape(len(x), -1)
        return self.gp.predict(x).reshape(len(x), -1)

    def predict(self, params):
        """(median, low, high) (m, 7) of the seven scores of a trial at poses `params` on 0..1:
        the posterior's median and central 90% interval."""
        mu, sd = self.predict_latent(params, return_std=True)
        return (self.warp.inverse(mu), self.warp.inverse(mu - Z90 * sd), self.warp.inverse(mu + Z90 * sd))

    def best(self, emotions: Sequence[str] = EMOTIONS, n_candidates=2048, n_local=6, keep=8, seed=0) -> Dict:
        """Per emotion the predicted best reachable score: the pose that maximizes its posterior
        mean (random candidates and the trials, then `n_local` rounds of local steps around the
        `keep` best), with the median and the 90% interval of a trial's score there.

        {emotion: {"score", "low", "high", "params", "best_trial"}}, best_trial the highest
        logged score of the emotion."""
        rng = np.random.default_rng(seed)
        d = len(self.bounds)
        cols = [EMOTIONS.index(e) for e in emotions]
        cand = np.vstack([rng.random((n_candidates, d)), self.normalize(self.params)])
        mu = self.predict_latent(cand, normalized=True)
        tops = {c: cand[np.argsort(-mu[:, c])[:keep]] for c in cols}
        step = 0.1
        for _ in range(n_local):
            batch = []
            for c in cols:
                around = np.repeat(tops[c], 32, axis=0)
                batch.append(np.clip(around + rng.normal(0.0, step, around.shape), 0.0, 1.0))
            pts = np.vstack(batch)
            mu = self.predict_latent(pts, normalized=True)
            for i, c in enumerate(cols):
                own = slice(i * keep * 32, (i + 1) * keep * 32)
                pool = np.vstack([tops[c], pts[own]])
                vals = np.r_[self.predict_latent(tops[c], normalized=True)[:, c], mu[own, c]]
                tops[c] = pool[np.argsort(-vals)[:keep]]
            step /= 2.0
        out = {}
        for e, c in zip(emotions, cols):
            poses = self.denormalize(tops[c])
            med, lo, hi = self.predict(poses)
            i = int(np.argmax(med[:, c]))
            out[e] = {"score": float(med[i, c]), "low": float(lo[i, c]), "high": float(hi[i, c]),
                      "params": [int(v) for v in poses[i]], "best_trial": float(self.scores[:, c].max())}
        return out

    # ---- what the kernel learned ---------------------------------------------------------------
    def hyperparameters(self):
        """{amplitude, length_scales, noise} of the shared kernel (standardized outputs, normalized poses)."""
        return {"amplitude": float(math.exp(self.theta[0])),
                "length_scales": [float(v) for v in np.exp(self.theta[1:-1])],
                "noise": float(math.exp(self.theta[-1]))}

    # ---- on disk ---------------------------------------------------------------------------------
    def save(self, folder, best=None):
        """Write self_model.npz (trials, bounds, log hyperparameters; no pickle) and
        self_model.yaml (what it was fitted on, the kernel, `best`); returns the folder."""
        os.makedirs(folder, exist_ok=True)
        np.savez(os.path.join(folder, NPZ), params=self.params, scores=self.scores, bounds=self.bounds,
                 theta=self.theta, emotions=np.array(EMOTIONS))
        meta = dict(self.meta)
        meta.setdefault("date", datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
        meta.update(trials=int(len(self.params)), emotions=list(EMOTIONS),
                    model={"kernel": "amplitude * Matern(nu=2.5, a length scale per parameter) + noise, "
                                     "shared by the seven outputs",
                           "scale": "logit of each score (eps %g), standardized per output; poses on [0, 1]"
                                    % self.warp.eps,
                           "hyperparameters": self.hyperparameters()})
        if best is not None:
            meta["best"] = best
        from .trial_log import write_yaml_atomic
        write_yaml_atomic(os.path.join(folder, META), meta)
        return folder

    @classmethod
    def load(cls, folder):
        """The model saved in `folder`, its posterior refitted with the saved hyperparameters."""
        path = os.path.join(folder, NPZ)
        if not os.path.isfile(path):
            raise SelfModelError("%s: no self-model (no %s)" % (folder, NPZ))
        with np.load(path, allow_pickle=False) as data:
            if [str(e) for e in data["emotions"]] != list(EMOTIONS):
                raise SelfModelError("%s: scores of emotions %s, not %s" % (path, list(data["emotions"]),
                                                                            list(EMOTIONS)))
            params, scores, bounds, theta = data["params"], data["scores"], data["bounds"], data["theta"]
        meta = {}
        if os.path.isfile(os.path.join(folder, META)):
            with open(os.path.join(folder, META)) as f:
                meta = yaml.safe_load(f) or {}
        return cls(params, scores, bounds, theta=theta, meta=meta)


def fitted_on(training: TrainingSet, robot, space_name, antagonists, scorer, face_lock) -> dict:
    """The YAML's record of what a model was fitted on."""
    return {"runs": [{"dir": r["dir"], "trials": int(r["used"]), "emotion": r.get("emotion")}
                     for r in training.runs],
            "skipped": [{"dir": r["dir"], "why": r["skipped"]} for r in training.skipped],
            "robot": {"name": robot.name, "sha256": robot.sha256, "file": robot.source},
            "space": space_name, "antagonists": antagonists, "scorer": scorer, "face_lock": face_lock}


def why_none(training: TrainingSet, runs_root: str, n_dirs: int) -> str:
    """The message when no compatible trial exists under `runs_root`."""
    if not n_dirs:
        return "no run directories under %s" % runs_root
    lines = ["no compatible trials under %s (%d run directories):" % (runs_root, n_dirs)]
    for r in training.skipped[:10]:
        lines.append("  %s: %s" % (os.path.basename(r["dir"]), r["skipped"]))
    for r in training.runs:
        if not r["used"]:
            lines.append("  %s: no ok trial with scores" % os.path.basename(r["dir"]))
    if len(training.skipped) > 10:
        lines.append("  ... and %d more" % (len(training.skipped) - 10))
    return "\n".join(lines)


def scorer_of_newest(run_dirs: Sequence[str], robot_sha256: str, settings: dict) -> Optional[dict]:
    """The scorer of the newest run (by its started time, else its name) of this robot, space and
    face lock among `run_dirs` (None: none): what a self-model is fitted for by default."""
    newest = None
    for d in run_dirs:
        try:
            with open(os.path.join(d, RUN)) as f:
                cfg = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError):
            continue
        if not isinstance(cfg, dict) or not isinstance(cfg.get("scorer"), dict):
            continue
        if mismatches(cfg, EMOTIONS[0], robot_sha256, dict(settings, objective="target")):
            continue
        key = (str(cfg.get("started", "")), os.path.basename(d))
        if newest is None or key > newest[0]:
            s = cfg["scorer"]
            newest = (key, {"backend": s.get("backend"), "version": None if s.get("version") is None
                            else str(s.get("version"))})
    return None if newest is None else newest[1]
