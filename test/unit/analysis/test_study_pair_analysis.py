"""analyze_ratings --mode pairwise on a simulated pairwise study: a known latent order is recovered, and set
beside the Likert ratings the same simulated panel gave the same stimuli."""

import os

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from borfeo_ros.analysis.studies import pair_study as PS
from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies.pairwise import pair_orders
from borfeo_ros.emotions import EMOTIONS

TARGETS = ("sadness", "fear")
PER_TARGET = 6


def simulated_study(tmp_path, n_participants=24, seed=0):
    """A manifest of 2 x 6 stimuli with known latent values; a panel answers pairs and 1..7 scales from them."""
    rng = np.random.default_rng(seed)
    rows, latent = [], {}
    for t in TARGETS:
        for k in range(PER_TARGET):
            s = "stim_%s_%d" % (t[:3], k)
            latent[s] = 1.2 * (k - (PER_TARGET - 1) / 2)          # evenly spread, k = 0 lowest
            rows.append(dict(stimulus=s, image="stimuli/%s.png" % s, condition="borfeo" if k % 2 else "prototype",
                             target=t, machine_score=""))
    manifest = pd.DataFrame(rows)
    manifest_path = str(tmp_path / "manifest.csv")
    manifest.to_csv(manifest_path, index=False)
    pairs = pair_orders(list(manifest["stimulus"]), n_participants, seed, groups=dict(zip(manifest["stimulus"],
                                                                                          manifest["target"])))
    comp, likert = [], []
    for p, g in pairs.groupby("participant"):
        bias, scale = rng.normal(0, 0.8), rng.uniform(0.5, 1.5)      # each rater's own use of the scale
        for r in g.itertuples():
            d = latent[r.stimulus_a] - latent[r.stimulus_b] + rng.normal(0, 0.6)
            choice = "tie" if abs(d) < 0.3 else ("a" if rng.random() < 1 / (1 + np.exp(-2 * d)) else "b")
            comp.append((p, r.position, r.group, r.stimulus_a, r.stimulus_b, choice))
        for m in manifest.itertuples():
            for e in EMOTIONS:
                v = 4 + scale * latent[m.stimulus] + bias if e == m.target else 2 + rng.normal(0, 1)
                v = int(np.clip(np.rint(v + rng.normal(0, 1.2)), 1, 7))
                likert.append((p, m.stimulus, m.condition, m.target, e, v))
    comp_path, likert_path = str(tmp_path / "comparisons.csv"), str(tmp_path / "ratings.csv")
    pd.DataFrame(comp, columns=PS.COMPARISONS_HEADER).to_csv(comp_path, index=False)
    pd.DataFrame(likert, columns=["participant", "stimulus", "condition", "target", "rated", "rating"]).to_csv(
        likert_path, index=False)
    return dict(manifest=manifest_path, comparisons=comp_path, likert=likert_path, latent=latent)


def test_a_known_latent_order_is_recovered_and_compared_with_the_likert_ratings(tmp_path, capsys):
    st = simulated_study(tmp_path)
    out = str(tmp_path / "analysis")
    assert R.main([st["comparisons"], "--mode", "pairwise", "-m", st["manifest"], "--likert", st["likert"],
                   "-o", out]) == 0
    printed = capsys.readouterr().out
    assert "Bradley-Terry scores of 12 stimuli" in printed and "all: Spearman rho" in printed
    scores = pd.read_csv(os.path.join(out, "bt_scores.csv"))
    assert set(scores["target"]) == set(TARGETS) and len(scores) == 12
    for t, g in scores.groupby("target"):
        rho = stats.spearmanr(g["score"], g["stimulus"].map(st["latent"]))[0]
        assert rho >= 0.94, (t, rho)                              # the order is recovered
        assert g["score"].sum() == pytest.approx(0.0, abs=1e-8)    # centred within the emotion
        assert (g["ci_low"] < g["score"]).all() and (g["score"] < g["ci_high"]).all()
        top, bottom = g.loc[g["score"].idxmax()], g.loc[g["score"].idxmin()]
        assert top["ci_low"] > bottom["ci_high"]                  # the extremes told apart
    agree = pd.read_csv(os.path.join(out, "bt_vs_likert.csv")).set_index("target")
    assert agree.loc["all", "n"] == 12 and agree.loc["all", "spearman"] > 0.8
    rho = agree.loc["all", "spearman"]
    assert agree.loc["all", "spearman_ci_low"] <= rho <= agree.loc["all", "spearman_ci_high"] + 1e-9
    for f in ("bt_scores.md", "bt_scores.png", "bt_vs_likert.md", "summary.md"):
        assert os.path.isfile(os.path.join(out, f)), f
    summary = open(os.path.join(out, "summary.md")).read()
    assert "Against the Likert ratings" in summary and "Wald, from the observed Fisher information" in summary


def test_bootstrap_intervals_over_participants(tmp_path):
    st = simulated_study(tmp_path, n_participants=12, seed=3)
    manifest = PS.load_manifest(st["manifest"])
    res = PS.analyze_pairwise(PS.load_comparisons(st["comparisons"], manifest), manifest, interval="bootstrap")
    s = res["scores"]
    assert res["n_participants"] == 12 and res["agreement"] is None
    assert (s["ci_low"] <= s["score"]).all() and (s["score"] <= s["ci_high"]).all()


def test_bad_comparison_files_are_refused_with_line_and_column(tmp_path, capsys):
    st = simulated_study(tmp_path, n_participants=2)
    df = pd.read_csv(st["comparisons"])
    bad = df.copy()
    bad.loc[1, "choice"] = "left"
    bad.loc[2, "stimulus_b"] = "stim_xxx"
    bad = pd.concat([bad, bad.iloc[[0]]])                           # a pair answered twice
    path = str(tmp_path / "bad.csv")
    bad.to_csv(path, index=False)
    assert R.main([path, "--mode", "pairwise", "-m", st["manifest"], "-o", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "line 3, column 'choice'" in err and "line 4, column 'stimulus_b'" in err and "already on line 2" in err
    assert R.main([st["comparisons"], "--mode", "pairwise", "-o", str(tmp_path / "y")]) == 2
    assert "needs the manifest" in capsys.readouterr().err
