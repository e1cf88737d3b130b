"""The run report: HTML pages from real-looking run folders."""

import base64
import json
import os
import subprocess
import sys
from html.parser import HTMLParser

import numpy as np
import pytest
import yaml

from borfeo_ros.analysis.reports import report as R
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA, REPO
from synthetic_runs import write_synthetic_run

FAST = dict(n_points=4, n_samples=10)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MAGIC = {"data:image/png;base64": PNG_MAGIC, "data:image/jpeg;base64": b"\xff\xd8\xff"}


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.imgs = [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("href", "src"):
            if a.get(key) is not None:
                self.refs.append((tag, key, a[key]))
        if tag == "img":
            self.imgs.append(a)


def parse(path):
    p = _Refs()
    with open(path, encoding="utf-8") as f:
        text = f.read()
    p.feed(text)
    return p, text


def check_refs(path):
    """Every href/src of a page resolves: data URIs decode to a non-empty PNG or JPEG, links exist."""
    p, text = parse(path)
    base = os.path.dirname(path)
    for tag, _key, ref in p.refs:
        if ref.startswith("data:"):
            head, payload = ref.split(",", 1)
            assert head in MAGIC, head
            data = base64.b64decode(payload, validate=True)
            assert data.startswith(MAGIC[head]) and len(data) > 60, (tag, len(data))
        elif ref.startswith("#"):
            assert ('id="%s"' % ref[1:]) in text
        else:
            assert "://" not in ref and not os.path.isabs(ref), ref
            assert os.path.isfile(os.path.join(base, ref.split("#")[0])), ref
    return p, text


@pytest.fixture(scope="module")
def runs_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    dirs = dict(
        big=write_synthetic_run(root, "sadness", n_trials=100, n_initial=10, failed=(5, 40), seed=0,
                                stamp="20261213-040000"),
        torn=write_synthetic_run(root, "sadness", n_trials=30, seed=1, stamp="20261213-050000", half_written=True),
        third=write_synthetic_run(root, "sadness", n_trials=40, seed=2, stamp="20261213-060000", with_best=False),
        happy=write_synthetic_run(root, "happiness", n_trials=15, n_initial=5, seed=3, stamp="20261213-070000"),
    )
    return str(root), dirs


def test_synthetic_run_looks_like_the_optimizers(runs_root):
    _, dirs = runs_root
    space = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
    assert space.n_dims == 12
    with open(os.path.join(dirs["big"], "run.yaml")) as f:
        meta = yaml.safe_load(f)
    assert meta["robot"]["file"] == "config/nikola.yaml" and meta["space"] == "symmetric"
    with open(os.path.join(dirs["big"], "trials.jsonl")) as f:
        trials = [json.loads(line) for line in f]
    assert [t["index"] for t in trials] == list(range(100))
    assert {t["phase"] for t in trials} == {"seed", "initial", "model"} and trials[0]["seed"] == "prototype"
    for t in trials:
        assert len(t["params"]) == 12
        assert all(lo <= p <= hi for p, (lo, hi) in zip(t["params"], space.bounds))
        assert t["values"] == space.to_values(t["params"]) and len(t["values"]) == 35
        assert set(t["scores"]) == set(EMOTIONS)
        if t["status"] == "ok":
            assert os.path.getsize(os.path.join(dirs["big"], t["image"])) > 0
        else:
            assert t["objective"] is None and t["image"] is None


@pytest.mark.slow
def test_single_run_report_is_complete(runs_root, tmp_path):
    _, dirs = runs_root
    res = R.write_report([dirs["big"]], str(tmp_path / "out"))   # default partial-dependence settings
    page = res.run_pages[os.path.normpath(dirs["big"])]
    assert os.path.isfile(page) and os.path.isfile(res.index)
    p, text = check_refs(page)
    check_refs(res.index)
    for heading in ("Summary", "Convergence", "Best expressions", "What the model learned"):
        assert "<h2>%s</h2>" % heading in text
    alts = [i.get("alt") for i in p.imgs]
    assert "convergence" in alts and "partial dependence" in alts and "scores of the best expressions" in alts
    assert "could not be rebuilt" not in text
    # prototype + the 5 best dissimilar from best.yaml, each image embedded
    with open(os.path.join(dirs["big"], "best.yaml")) as f:
        best = yaml.safe_load(f)
    thumbs = [i for i in p.imgs if i.get("class") == "face"]
    assert [i["alt"] for i in thumbs] == ["prototype (trial 0)"] + [
        "#%d trial %d" % (k, t["index"]) for k, t in enumerate(best["top_k"], 1)]
    # axis names from the robot file label the partial dependence (spot check via the summary text)
    s = R.summary(R.read_run(dirs["big"]))
    assert s["trials"] == 100 and s["failed"] == 2
    assert s["best_index"] == best["index"] and s["best_objective"] == pytest.approx(best["objective"])
    assert s["prototype_index"] == 0 and s["scorer"] == "minixception" and s["scorer_version"] == "fer-1.0"
    assert s["wall_time"] > 100 and s["busy_time"] > 100
    assert "%.3f (trial %d)" % (best["objective"], best["index"]) in text
    assert "minixception fer-1.0" in text


def test_half_written_last_line_is_dropped_and_noted(runs_root, tmp_path):
    _, dirs = runs_root
    res = R.write_report([dirs["torn"]], str(tmp_path / "out"), with_model=False)
    page = res.run_pages[os.path.normpath(dirs["torn"])]
    _, text = check_refs(page)
    assert "half-written" in text
    assert any("half-written" in n for n in res.notes[os.path.basename(dirs["torn"])])
    assert R.summary(R.read_run(dirs["torn"]))["trials"] == 30


def test_several_runs_aggregate_per_emotion(runs_root, tmp_path):
    root, dirs = runs_root
    res = R.write_report([root], str(tmp_path / "out"), with_model=False)
    assert set(res.emotion_pages) == {"sadness"}            # happiness has one run only
    assert len(res.run_pages) == 4 and not res.errors
    for page in list(res.run_pages.values()) + list(res.emotion_pages.values()) + [res.index]:
        check_refs(page)
    p, text = check_refs(res.emotion_pages["sadness"])
    hrefs = {r for _, k, r in p.refs if k == "href"}
    assert {os.path.basename(res.run_pages[os.path.normpath(dirs[k])]) for k in ("big", "torn", "third")} <= hrefs
    p, _ = parse(res.index)
    hrefs = {r for _, k, r in p.refs if k == "href"}
    assert {os.path.basename(x) for x in res.run_pages.values()} | {"emotion_sadness.html"} <= hrefs
    # median / IQR of best-so-far over the runs
    runs = [R.read_run(dirs[k]) for k in ("big", "torn", "third")]
    x, m = R.aggregate_best_so_far(runs)
    assert m.shape == (3, 100) and np.isnan(m[1, 30:]).all() and np.isfinite(m[0]).all()
    assert np.nanmedian(m[:, 20]) == pytest.approx(np.median([R.best_so_far(r.trials)[2][20] for r in runs]))
    assert all(np.all(np.diff(row[np.isfinite(row)]) >= 0) for row in m)


def test_best_so_far_skips_failed_trials():
    trials = [dict(index=0, status="ok", objective=0.2), dict(index=1, status="failed", objective=None),
              dict(index=2, status="ok", objective=0.1), dict(index=3, status="ok", objective=0.5, face_found=True),
              dict(index=4, status="ok", objective=0.9, face_found=False)]
    idx, obj, best = R.best_so_far(trials)
    assert idx.tolist() == [0, 1, 2, 3, 4]
    assert np.isnan(obj[1]) and np.isnan(obj[4])
    assert best.tolist() == [0.2, 0.2, 0.2, 0.5, 0.5]
    _, _, best = R.best_so_far([dict(index=0, status="failed", objective=None), dict(index=1, objective=0.3)])
    assert np.isnan(best[0]) and best[1] == 0.3


@pytest.mark.slow
def test_model_uses_robot_name_when_file_missing_and_fails_gracefully(tmp_path):
    d = write_synthetic_run(tmp_path, "fear", n_trials=12, n_initial=4, robot_file_in_yaml="gone/nikola.yaml")
    path, note = R.resolve_robot_file(R.read_run(d).meta, d)
    assert os.path.samefile(path, NIKOLA) and "by robot name" in note
    res = R.write_report([d], str(tmp_path / "out1"), **FAST)
    _, text = check_refs(res.run_pages[os.path.normpath(d)])
    assert 'alt="partial dependence"' in text and "by robot name" in text

    with open(os.path.join(d, "run.yaml")) as f:
        meta = yaml.safe_load(f)
    meta["robot"] = dict(name="nosuchrobot", file="gone/nosuchrobot.yaml", sha256="0" * 64)
    with open(os.path.join(d, "run.yaml"), "w") as f:
        yaml.safe_dump(meta, f)
    res = R.write_report([d], str(tmp_path / "out2"), **FAST)
    _, text = check_refs(res.run_pages[os.path.normpath(d)])
    assert "The model could not be rebuilt" in text and "gone/nosuchrobot.yaml" in text
    assert 'alt="convergence"' in text


def test_run_without_prototype_best_yaml_or_successes(tmp_path):
    d = write_synthetic_run(tmp_path, "anger", n_trials=6, n_initial=3, with_prototype=False, with_best=False,
                            failed=(0, 1, 2, 3, 4, 5))
    res = R.write_report([d], str(tmp_path / "out"), **FAST)
    p, text = check_refs(res.run_pages[os.path.normpath(d)])
    s = R.summary(R.read_run(d))
    assert s["failed"] == 6 and s["best_index"] is None and s["prototype_index"] is None
    assert "none (no prototype seed trial)" in text and "The model could not be rebuilt" in text
    assert not [i for i in p.imgs if i.get("class") == "face"]


def test_cli_default_out_dir_and_roslaunch_args(runs_root, tmp_path):
    _, dirs = runs_root
    d = write_synthetic_run(tmp_path, "surprise", n_trials=8, n_initial=3)
    assert R.main([d, "--no-model"]) == 0
    assert os.path.isfile(os.path.join(d, "report", "index.html"))
    assert R.main([str(tmp_path / "nothing_here")]) == 2
    out = str(tmp_path / "cli")
    proc = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "report"), d, "--out", out,
                           "--no-model", "__name:=report", "__log:=/tmp/x.log"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    check_refs(os.path.join(out, "surprise_20261213-040000.html"))


def test_the_summary_names_the_runs_acquisition(runs_root):
    from borfeo_ros.analysis.reports.report_html import _summary_rows
    from borfeo_ros.analysis.reports.report_run import optimizer_description
    _, dirs = runs_root
    s = R.summary(R.read_run(dirs["happy"]))     # a run.yaml without the setting: the paper's GP-UCB
    assert s["acquisition"] == "ucb"
    assert dict(_summary_rows(s))["optimizer"].startswith("GP-UCB (skopt LCB), kappa")
    assert "Thompson" not in s["optimizer"]
    meta = dict(R.read_run(dirs["happy"]).meta, thompson_every=3, acq_search="local")
    assert optimizer_description(meta) == ("GP-UCB (searched from the best points seen and the bounds), kappa %s, "
                                           "1 in 3 exploring proposals a Thompson draw" % meta["kappa"])
    s["optimizer"] = optimizer_description(dict(meta, acquisition="logei"))
    row = dict(_summary_rows(s))["optimizer"]
    assert row.startswith("log expected improvement (LogEI)") and "kappa" not in row and "Thompson" not in row


def test_the_model_of_a_run_of_a_removed_variant_is_its_own_gp(runs_root):
    """A run of LogEI (a removed setting) does not resume, but its report still shows its GP."""
    from borfeo_ros.analysis.reports.report_model import rebuild_optimizer
    _, dirs = runs_root
    run = R.read_run(dirs["happy"])
    run.meta.update(acquisition="logei", gp_prior="dim_scaled", gp_prior_until=40)
    opt, _, notes = rebuild_optimizer(run)
    assert opt.settings.gp.gp_prior == "dim_scaled" and opt.map_phase
    assert not any("unreadable" in n for n in notes)


def test_the_convergence_legend_names_the_runs_acquisition(runs_root):
    from borfeo_ros.analysis.reports.report_figures import plot_convergence
    _, dirs = runs_root
    run = R.read_run(dirs["happy"])

    def labels():
        return [t.get_text() for t in plot_convergence(run).axes[0].get_legend().get_texts()]

    assert "model (GP-UCB)" in labels()       # a run.yaml without the setting
    run.meta["acquisition"] = "logei"
    assert "model (LogEI)" in labels() and "model (GP-UCB)" not in labels()


# ---- the model plot: the few dimensions of largest effect ----------------------------------------------------

def test_the_model_plot_draws_the_dimensions_the_objective_depends_on():
    from borfeo_ros.analysis.reports.report_model import dimension_effects, dimension_label, drawn_dimensions
    from borfeo_ros.run.optimizer import ExpressionOptimizer
    space = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
    lo, hi = (np.array([b[k] for b in space.bounds], float) for k in (0, 1))
    rng = np.random.default_rng(0)
    xs = [[int(rng.integers(a, b + 1)) for a, b in space.bounds] for _ in range(40)]

    def objective(x):               # a bump of 0.5 along dimension 2, a slope of 0.25 along 7, nothing else
        u = (np.asarray(x, float) - lo) / (hi - lo)
        return float(0.2 + 0.5 * np.exp(-((u[2] - 0.7) / 0.25) ** 2) + 0.25 * u[7])

    opt = ExpressionOptimizer(space, n_initial=0, seed=0, acq_optimizer="sampling", initial_point_generator="random")
    opt.tell_many(xs, [objective(x) for x in xs])
    effects = dimension_effects(opt, n_points=8, n_samples=20)
    assert [i for i, _, _ in effects[:2]] == [2, 7]
    assert effects[0][1] == pytest.approx(0.5, abs=0.1) and effects[1][1] == pytest.approx(0.25, abs=0.06)
    assert effects[0][2] < effects[2][2]                  # a short length scale: the dimension matters
    assert drawn_dimensions(effects, 5) == [2, 7]          # flat dimensions are left out, not drawn as blanks
    assert drawn_dimensions(effects, 1) == [2]
    fig = R.plot_partial_dependence(opt, space, n_points=4, n_samples=10, dims=[2, 7])
    labels = {t for a in fig.axes for t in (a.get_xlabel(), a.get_ylabel())} - {"", "Partial dependence"}
    assert labels == {dimension_label(space.dimensions[i]) for i in (2, 7)}
    assert min(a.xaxis.label.get_fontsize() for a in fig.axes if a.get_xlabel()) >= 9     # readable


@pytest.mark.slow
def test_the_run_page_draws_few_dimensions_and_lists_all(runs_root, tmp_path):
    _, dirs = runs_root
    res = R.write_report([dirs["big"]], str(tmp_path / "out"), pd_dims=4, **FAST)
    _, text = check_refs(res.run_pages[os.path.normpath(dirs["big"])])
    table = text[text.index('<table class="dims">'):]
    table = table[:table.index("</table>")]
    assert table.count("<tr>") == 1 + 12 and table.count(">drawn<") == 4


# ---- the best-so-far line and the summary agree ---------------------------------------------------------------

def test_a_confirmed_best_is_the_summarys_and_is_drawn_beside_the_observed_peak(tmp_path):
    # 3 candidates re-filmed twice each: the kept pose's mean is neither its last trial's value nor the peak
    d = write_synthetic_run(tmp_path, "sadness", n_trials=18, n_initial=5, confirm=6, confirm_top=3, seed=3)
    with open(os.path.join(d, "best.yaml")) as f:
        best = yaml.safe_load(f)
    run = R.read_run(d)
    peak = max((t for t in run.trials if t["status"] == "ok"), key=lambda t: t["objective"])
    assert best["rule"]["rule"] == "confirmed" and best["objective"] < peak["objective"]   # the case
    assert best["objective"] != [t for t in run.trials if t["index"] == best["index"]][0]["objective"]
    s = R.summary(run)
    assert s["best_objective"] == pytest.approx(best["objective"]) and s["best_index"] == best["index"]
    assert (s["observed_best_objective"], s["observed_best_index"]) == (peak["objective"], peak["index"])
    ax = R.plot_convergence(run).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "best observed so far (peak %.3f, trial %d)" % (peak["objective"], peak["index"]) in labels
    assert "confirmed best %.3f (trial %d: mean of 2 re-filmed trials)" % (best["objective"], best["index"]) in labels
    confirmed = [line for line in ax.get_lines() if line.get_label().startswith("confirmed best")]
    assert np.allclose(confirmed[0].get_ydata(), best["objective"])
    res = R.write_report([d], str(tmp_path / "out"), with_model=False)
    _, text = check_refs(res.run_pages[os.path.normpath(d)])
    assert ("%.3f (trial %d), confirmed: the mean of its 2 re-filmed trials, as best.yaml keeps it; the highest "
            "single trial: %.3f (trial %d)" % (best["objective"], best["index"], peak["objective"], peak["index"])
            in text)
    assert "#1 trial %d<br>objective %.3f<br>confirmed best %.3f, the mean of its 2 re-filmed trials" % (
        best["index"], [t for t in run.trials if t["index"] == best["index"]][0]["objective"], best["objective"]) \
        in text                                            # the gallery's caption of the best says it too


def test_without_a_confirm_phase_the_best_so_far_is_the_summarys(runs_root):
    _, dirs = runs_root
    run = R.read_run(dirs["happy"])
    ax = R.plot_convergence(run).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "best so far" in labels and not [x for x in labels if "confirmed" in x]
    _, _, best = R.best_so_far(run.trials)
    assert np.nanmax(best) == pytest.approx(R.summary(run)["best_objective"])


# ---- "all runs": every run under the runs root ----------------------------------------------------------------

def rows_of(path):
    """The index's table rows as lists of cell texts."""
    class Rows(HTMLParser):
        def __init__(self):
            super().__init__()
            self.rows, self.cell = [], None

        def handle_starttag(self, tag, attrs):
            if tag == "tr":
                self.rows.append([])
            elif tag == "td":
                self.cell = ""

        def handle_endtag(self, tag):
            if tag == "td":
                self.rows[-1].append(self.cell)
                self.cell = None

        def handle_data(self, data):
            if self.cell is not None:
                self.cell += data

    p = Rows()
    with open(path, encoding="utf-8") as f:
        p.feed(f.read())
    return [r for r in p.rows if r]


def test_all_runs_lists_every_run_under_the_root_newest_first(tmp_path):
    root = tmp_path / "runs"
    old = write_synthetic_run(root, "fear", n_trials=6, n_initial=3, stamp="20261210-080000", outcome="failed")
    mid = write_synthetic_run(root, "happiness", n_trials=8, n_initial=3, stamp="20261211-080000", outcome="done")
    new = write_synthetic_run(root, "sadness", n_trials=7, n_initial=3, stamp="20261212-080000")   # no outcome.yaml
    os.makedirs(str(root / "library"))                                   # not a run: not listed
    broken = root / "anger_20261209-080000"
    os.makedirs(str(broken))
    (broken / "trials.jsonl").write_text("")
    (broken / "run.yaml").write_text("emotion: [unclosed\n")
    R.write_report([mid], with_model=False)                             # mid has its own report already
    res = R.write_report([new], with_model=False)
    assert not res.errors and len(res.unread) == 1 and "anger_20261209-080000" in res.unread[0]
    p, text = check_refs(res.index)                                     # the links to other reports resolve
    rows = rows_of(res.index)
    assert [r[0] for r in rows] == [os.path.basename(d) for d in (new, mid, old)]
    assert [(r[2], r[3], r[4]) for r in rows] == [("sadness", "\u2013", "7 of 7"), ("happiness", "done", "8 of 8"),
                                                  ("fear", "failed", "6 of 6")]
    assert rows[1][6] == "%.3f" % R.summary(R.read_run(mid))["best_objective"]
    hrefs = [r for t, k, r in p.refs if t == "a"]
    assert os.path.basename(res.run_pages[os.path.normpath(new)]) in hrefs
    assert os.path.join("..", "..", os.path.basename(mid), "report", os.path.basename(mid) + ".html") in hrefs
    assert rows[2][-1] == "none yet" and "could not be read" in text and "library" not in [r[0] for r in rows]


def test_runs_root_names_the_folder_the_index_lists(tmp_path):
    a = write_synthetic_run(tmp_path / "a", "fear", n_trials=5, n_initial=2, stamp="20261210-080000")
    b = write_synthetic_run(tmp_path / "b", "anger", n_trials=5, n_initial=2, stamp="20261211-080000")
    assert R.main([a, "--no-model", "--runs-root", str(tmp_path / "b")]) == 0
    index = os.path.join(a, "report", "index.html")
    assert {r[0] for r in rows_of(index)} == {os.path.basename(a), os.path.basename(b)}
    assert R.main([a, "--no-model"]) == 0
    assert [r[0] for r in rows_of(index)] == [os.path.basename(a)]
    assert R.main([a, "--no-model", "--runs-root", str(tmp_path / "nowhere")]) == 2


@pytest.mark.parametrize("meta, initial", [
    ({"emotion": "fear", "n_initial": 7}, 7),                                          # a cold start
    ({"emotion": "fear", "n_initial": 7, "warm_start": "prior_mean", "prior_trials": {"trials": 40}}, 0),
    ({"emotion": "fear", "n_initial": 7, "warm_start": "told", "prior_trials": {"trials": 3}}, 4),
    ({"emotion": "fear", "n_initial": 7, "warm_start": "prior_mean", "prior_trials": {"trials": 0}}, 7),
    ({"emotion": "fear", "n_initial": 7, "n_trials": "many"}, 7),                     # unreadable: as stored
])
def test_the_optimizer_row_counts_the_initial_points_the_run_planned(meta, initial):
    from borfeo_ros.analysis.reports.report_run import planned_initial
    assert planned_initial(meta) == initial
