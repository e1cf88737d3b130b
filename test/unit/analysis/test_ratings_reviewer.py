"""The reviewer's statistics: recognition and confusion, the mixed model, ICC, attention checks, power."""

import os

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies import study_stats as T
from borfeo_ros.analysis.studies import synthetic as S
from borfeo_ros.emotions import EMOTIONS


def rows_for(participant, stimulus, condition, target, ratings):
    return [dict(participant=participant, stimulus=stimulus, condition=condition, target=target, rated=e,
                 rating=r) for e, r in zip(EMOTIONS, ratings)]


# --- recognition ---------------------------------------------------------------------------------

def test_recognition_and_confusion_by_hand():
    #                     anger disgust fear happy sad surprise neutral
    rows = (rows_for("P1", "s1", "prototype", "fear", [1, 1, 6, 1, 1, 2, 1])       # fear seen
            + rows_for("P2", "s1", "prototype", "fear", [1, 1, 5, 1, 1, 5, 1])     # tie fear/surprise
            + rows_for("P1", "s2", "borfeo", "fear", [1, 1, 2, 1, 1, 7, 1])        # surprise seen
            + rows_for("P2", "s2", "borfeo", "fear", [7, 1, 2, 1, 1, 2, 1]))       # anger seen
    df = pd.DataFrame(rows)
    m = T.confusion_matrix(df, "prototype")
    assert m.loc["fear", "fear"] == pytest.approx(0.75) and m.loc["fear", "surprise"] == pytest.approx(0.25)
    assert m.loc["fear"].sum() == pytest.approx(1.0)
    b = T.confusion_matrix(df, "borfeo")
    assert b.loc["fear", "fear"] == 0 and b.loc["fear", "anger"] == pytest.approx(0.5)
    rec = T.recognition(df).set_index("condition")
    assert rec.loc["prototype", "rate"] == pytest.approx(0.75)
    assert rec.loc["prototype", "most_confused"] == "surprise" and rec.loc["prototype", "n_votes"] == 2
    assert rec.loc["borfeo", "rate"] == 0.0


def test_recognition_names_no_confusion_when_every_answer_is_the_target():
    rows = (rows_for("P1", "s1", "prototype", "fear", [1, 1, 6, 1, 1, 2, 1])
            + rows_for("P2", "s1", "prototype", "fear", [2, 1, 7, 1, 1, 1, 1])
            + rows_for("P1", "s2", "borfeo", "fear", [1, 1, 2, 1, 1, 7, 1])
            + rows_for("P2", "s2", "borfeo", "fear", [1, 1, 7, 1, 1, 1, 1]))
    rec = T.recognition(pd.DataFrame(rows)).set_index("condition")
    assert rec.loc["prototype", "rate"] == 1.0
    assert rec.loc["prototype", "most_confused"] == "none" and rec.loc["prototype", "confused_share"] == 0.0
    assert rec.loc["borfeo", "most_confused"] == "surprise"


def test_recognition_reports_hu_beside_the_raw_rate_and_it_does_not_reward_one_answer_for_everything():
    """A rater who sees fear in every face has a raw fear rate of 1, but Hu = 1/2 with two balanced targets."""
    rows = []
    for p in ("P1", "P2", "P3"):
        for s, t in (("s1", "fear"), ("s2", "sadness"), ("s3", "fear"), ("s4", "sadness")):
            rows += rows_for(p, s, "borfeo", t, [1, 1, 7, 1, 1, 1, 1])                      # always fear
            rows += rows_for(p, "p" + s, "prototype", t,
                             [1, 1, 7, 1, 1, 1, 1] if t == "fear" else [1, 1, 1, 1, 7, 1, 1])   # always right
    rec = T.recognition(pd.DataFrame(rows)).set_index(["condition", "target"])
    b = rec.loc[("borfeo", "fear")]
    assert b["rate"] == 1.0 and b["hu"] == pytest.approx(0.5)          # 12 hits^2 / (12 x 24)
    assert rec.loc[("borfeo", "sadness"), "rate"] == 0.0 and rec.loc[("borfeo", "sadness"), "hu"] == 0.0
    assert b["hu_chance"] == pytest.approx(0.5 * 1.0)                   # half the stimuli x all answers
    pr = rec.loc[("prototype", "fear")]
    assert pr["rate"] == 1.0 and pr["hu"] == 1.0 and pr["hu_chance"] == pytest.approx(0.25)
    assert np.isnan(pr["hu_p"])                                        # every rater alike: no spread to test
    for col in ("hu", "hu_chance", "hu_t", "hu_p"):
        assert col in rec.columns


# --- mixed model ---------------------------------------------------------------------------------

def closed_form_crossed(d):
    """Balanced crossed design: REML = the ANOVA (expected mean squares) estimates, fixed effects = cell means."""
    w = d.pivot(index="participant", columns="stimulus", values="value")
    n_p, n_s = w.shape
    cell = d.groupby("stimulus")[["condition", "target"]].first().loc[w.columns]
    y = w.to_numpy(float)
    g, pm, sm = y.mean(), y.mean(axis=1), y.mean(axis=0)
    keys = [cell["condition"].to_numpy(), cell["target"].to_numpy()]
    cm = pd.Series(sm).groupby(keys).transform("mean").to_numpy()
    n_cells = len(set(zip(*keys)))
    ms_p = n_s * ((pm - g) ** 2).sum() / (n_p - 1)
    ms_s = n_p * ((sm - cm) ** 2).sum() / (n_s - n_cells)
    ms_e = ((y - pm[:, None] - sm[None, :] + g) ** 2).sum() / ((n_p - 1) * (n_s - 1))
    var = dict(residual=ms_e, participant=(ms_p - ms_e) / n_s, stimulus=(ms_s - ms_e) / n_p)
    is_b = (cell["condition"] == "borfeo").to_numpy()
    diff = sm[is_b].mean() - sm[~is_b].mean()
    m = is_b.sum()                           # stimuli per condition
    se = np.sqrt(2 * (var["stimulus"] + var["residual"] / n_p) / m)
    return var, diff, se


def test_mixed_model_matches_the_closed_form_of_a_balanced_crossed_design():
    st = S.simulate_study(n_participants=24, photos_per_cell=3, emotions=["anger", "fear", "sadness"],
                          condition_effect=0.5, participant_sd=0.6, stimulus_sd=0.5, noise_sd=1.0, seed=3)
    ratings = R.validate_ratings(st.ratings)
    mx = T.mixed_model(ratings, "target")
    assert mx.converged
    var, diff, se = closed_form_crossed(T._mixed_data(ratings, "target"))
    for k in ("participant", "stimulus", "residual"):
        assert mx.variances[k] == pytest.approx(var[k], rel=2e-3)
    assert mx.condition["estimate"] == pytest.approx(diff, abs=1e-6)
    assert mx.condition["se"] == pytest.approx(se, rel=2e-3)
    assert mx.interaction["df"] == 2


def test_compare_with_anova_flags_disagreement():
    mx = T.MixedResult(measure="target", n_obs=10, fixed=pd.DataFrame(),
                       variances=dict(participant=0.2, stimulus=0.1, residual=1.0),
                       condition=dict(estimate=0.3, se=0.2, z=1.5, p=0.13),
                       interaction=dict(chi2=20.0, df=2, p=4.5e-5), converged=True, method="lbfgs")
    table = pd.DataFrame(dict(Source=["condition", "emotion", "condition * emotion"], p_unc=[0.001, 0.2, 0.01],
                              p_GG_corr=[np.nan, 0.25, 0.02]))
    c = T.compare_with_anova(mx, table).set_index("effect")
    assert not c.loc["condition", "agree"] and c.loc["condition * emotion", "agree"]
    assert c.loc["condition * emotion", "p_rm_anova"] == 0.02          # Greenhouse-Geisser p where there is one
    md = "\n".join(R._mixed_markdown(mx, c.reset_index(), 0.05))
    assert "disagree on condition" in md and "disagree on condition *" not in md


# --- ICC -----------------------------------------------------------------------------------------

def test_icc_reproduces_pingouins_documented_example():
    """pingouin's docs: wine quality by 4 judges (ICC(1,1) 0.728 ... ICC(C,k) 0.915)."""
    import pingouin as pg
    wine = pg.read_dataset("icc")
    documented = {"ICC(1,1)": (0.728, 11.680, 7, 24), "ICC(A,1)": (0.728, 11.787, 7, 21),
                  "ICC(C,1)": (0.729, 11.787, 7, 21), "ICC(1,k)": (0.914, 11.680, 7, 24),
                  "ICC(A,k)": (0.914, 11.787, 7, 21), "ICC(C,k)": (0.915, 11.787, 7, 21)}
    # The same data as a rating study: wines are stimuli, judges participants, one rated emotion.
    as_study = pd.DataFrame(dict(participant=wine["Judge"].astype(str), stimulus="w" + wine["Wine"].astype(str),
                                 rated="anger", rating=wine["Scores"]))
    icc, per = T.rater_reliability(as_study)
    got = icc.set_index("Type")
    for typ, (v, f, df1, df2) in documented.items():
        assert round(got.loc[typ, "ICC"], 3) == v
        assert round(got.loc[typ, "F"], 3) == f
        assert (got.loc[typ, "df1"], got.loc[typ, "df2"]) == (df1, df2)
    assert list(got.loc["ICC(1,1)", ["ci95_low", "ci95_high"]]) == [0.43, 0.93]
    assert sorted(per["participant"]) == ["A", "B", "C", "D"] and per["r_with_others"].between(-1, 1).all()


# --- attention checks ----------------------------------------------------------------------------

def write_attention(path, rows):
    pd.DataFrame(rows, columns=["participant", "check", "rated", "expected", "rating"]).to_csv(path, index=False)


@pytest.mark.slow
def test_attention_report_and_drop(tmp_path):
    st = S.simulate_study(n_participants=6, photos_per_cell=1, emotions=["anger", "fear"], seed=1)
    ratings = R.validate_ratings(st.ratings)
    att = str(tmp_path / "attention.csv")
    write_attention(att, [("P01", 1, "surprise", 2, 2), ("P01", 2, "anger", 6, 6),
                          ("P02", 1, "surprise", 2, 5), ("P02", 2, "anger", 6, 6),
                          ("P03", 1, "fear", 3, 3)])
    a = R.analyze_study(ratings, attention=att, mixed=False)
    t = a.attention.set_index("participant")
    assert t.loc["P02", "failed"] == 1 and t.loc["P02", "fails"] and not t.loc["P01", "fails"]
    assert "P02" in a.participants                                   # reported, not dropped
    assert "P02" in R.summary_markdown(a) and "--drop-inattentive" in R.summary_markdown(a)
    d = R.analyze_study(ratings, attention=att, drop_inattentive=True, mixed=False)
    assert "P02" not in d.participants and "attention" in d.dropped["P02"]
    lenient = R.analyze_study(ratings, attention=att, drop_inattentive=True, max_failed_checks=1, mixed=False)
    assert "P02" in lenient.participants
    write_attention(att, [("P01", 1, "surprise", 2, 9)])
    with pytest.raises(R.RatingsFileError, match="line 2, column 'rating'.*outside 1..7"):
        T.load_attention(att)


def test_cli_finds_attention_beside_the_ratings(tmp_path, capsys):
    st = S.simulate_study(n_participants=5, photos_per_cell=1, emotions=["anger", "fear"], seed=4)
    st.ratings.to_csv(tmp_path / "ratings.csv", index=False)
    write_attention(str(tmp_path / "attention.csv"), [("P03", 1, "fear", 4, 1)])
    out = str(tmp_path / "an")
    assert R.main([str(tmp_path / "ratings.csv"), "-o", out, "--drop-inattentive", "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert "attention checks:" in err and "dropped participant P03" in err
    assert os.path.isfile(os.path.join(out, "attention.csv"))
    os.remove(str(tmp_path / "attention.csv"))
    with pytest.raises(SystemExit):
        R.main([str(tmp_path / "ratings.csv"), "-o", out, "--drop-inattentive"])


# --- power ---------------------------------------------------------------------------------------

def noncentral_power(dz, n, alpha):
    df = n - 1
    t = stats.t.ppf(1 - alpha / 2, df)
    nc = dz * np.sqrt(n)
    return stats.nct.sf(t, df, nc) + stats.nct.cdf(-t, df, nc)


def test_power_against_the_noncentral_t():
    st = S.simulate_study(n_participants=20, photos_per_cell=2, emotions=["anger", "fear"],
                          condition_effect=0.4, seed=5)
    cells = R.target_cells(R.validate_ratings(st.ratings))
    pw = T.power_analysis(cells).set_index("effect")
    main = pw.loc["condition (all emotions)"]
    wide = cells.pivot_table(index="participant", columns=["condition", "emotion"], values="value")
    diff = (wide["borfeo"] - wide["prototype"]).mean(axis=1).to_numpy()
    assert main["dz"] == pytest.approx(diff.mean() / diff.std(ddof=1))
    assert main["power_now"] == pytest.approx(noncentral_power(main["dz"], 20, 0.05), abs=1e-4)
    n80 = int(main["n_for_80"])
    assert noncentral_power(main["dz"], n80, 0.05) >= 0.8 > noncentral_power(main["dz"], n80 - 1, 0.05)
    assert pw.loc["fear", "alpha"] == pytest.approx(0.025)


@pytest.mark.slow
def test_report_has_the_reviewer_sections(tmp_path):
    st = S.simulate_study(n_participants=8, photos_per_cell=2, emotions=["anger", "fear", "sadness"],
                          condition_effect=0.8, stimulus_sd=0.2, seed=6)
    a = R.analyze_study(R.validate_ratings(st.ratings), st.manifest)
    written = R.write_report(a, str(tmp_path))
    names = {os.path.basename(p) for p in written}
    for f in ("recognition.csv", "confusion_borfeo.csv", "confusion.png", "icc.csv", "power.csv",
              "mixed_target.csv", "mixed_vs_anova_target.md"):
        assert f in names
    md = open(os.path.join(str(tmp_path), "summary.md")).read()
    for h in ("## Recognition", "Linear mixed model", "## Rater reliability", "## Power for the next study",
              "![confusion](confusion.png)"):
        assert h in md
    assert os.path.getsize(os.path.join(str(tmp_path), "confusion.png")) > 5000
