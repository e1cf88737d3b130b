"""Loading/validating rating files, the analysis pipeline, the report and the CLI."""

import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies import synthetic as S
from borfeo_ros.emotions import EMOTIONS

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
FIX = os.path.join(REPO, "test", "fixtures", "analysis")
RATINGS = os.path.join(FIX, "ratings_small.csv")
MANIFEST = os.path.join(FIX, "manifest_small.csv")
# ratings_small.csv: 3 participants (P01 lines 2-29, P02 30-57, P03 58-85) x
# 4 stimuli (stim_001..004: happiness/sadness x prototype/borfeo) x 7 emotions.


def fixture_lines():
    with open(RATINGS) as f:
        return f.read().splitlines()


def write(tmp_path, lines, name="ratings.csv"):
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return str(p)


def edit(tmp_path, line_no, column, value):
    """The fixture with ``column`` of file line ``line_no`` set to ``value``."""
    lines = fixture_lines()
    header = lines[0].split(",")
    fields = lines[line_no - 1].split(",")
    fields[header.index(column)] = value
    lines[line_no - 1] = ",".join(fields)
    return write(tmp_path, lines)


def expect_error(path, line, column, *fragments, **kw):
    with pytest.raises(R.RatingsFileError) as ei:
        R.load_ratings(path, **kw)
    e = ei.value
    msg = str(e)
    assert e.line == line, msg
    assert e.column == column, msg
    if line is not None:
        assert "line %d" % line in msg
    assert "'%s'" % column in msg
    for frag in fragments:
        assert frag in msg, msg
    return e


# --- loading -------------------------------------------------------------------

def test_fixture_loads():
    df = R.load_ratings(RATINGS)
    assert list(df.columns) == list(R.RATINGS_COLUMNS) + ["line"]
    assert len(df) == 84 and df["line"].tolist() == list(range(2, 86))
    assert df["rating"].between(1, 7).all()
    assert df.attrs["dropped"] == {}


def test_labels_are_case_and_space_insensitive_and_semicolons_work(tmp_path):
    lines = fixture_lines()
    lines = [lines[0].upper()] + [l.replace("borfeo", " BORFEO ").replace("sadness", "Sadness") for l in lines[1:]]
    lines = [l.replace(",", ";") for l in lines]
    p = tmp_path / "r.csv"
    p.write_bytes(("\ufeff" + "\r\n".join(lines) + "\r\n\r\n").encode("utf-8"))
    df = R.load_ratings(str(p))
    assert set(df["condition"]) == {"prototype", "borfeo"}
    assert "sadness" in set(df["target"])


@pytest.mark.parametrize("line,column,value,fragment", [
    (5, "rating", "8", "outside 1..7"),
    (5, "rating", "0", "outside 1..7"),
    (33, "rating", "abc", "not an integer"),
    (40, "rating", "3.5", "not an integer"),
    (41, "rating", "", "empty"),
    (7, "condition", "human", "unknown condition 'human'"),
    (8, "target", "joy", "unknown target 'joy'"),
    (9, "rated", "contempt", "unknown rated 'contempt'"),
    (10, "participant", "", "empty participant"),
])
def test_bad_values_name_line_and_column(tmp_path, line, column, value, fragment):
    expect_error(edit(tmp_path, line, column, value), line, column, fragment)


def test_all_problems_listed(tmp_path):
    lines = fixture_lines()
    lines[4] = lines[4].rsplit(",", 1)[0] + ",9"
    lines[9] = lines[9].rsplit(",", 1)[0] + ",x"
    e = expect_error(write(tmp_path, lines), 5, "rating", "2 problems in total", "line 10, column 'rating'")
    assert [p[0] for p in e.problems] == [5, 10]


def test_missing_column(tmp_path):
    lines = [",".join(l.split(",")[:4] + l.split(",")[5:]) for l in fixture_lines()]  # no 'rated'
    expect_error(write(tmp_path, lines), 1, "rated", "missing column(s) 'rated'")


def test_empty_file_and_header_only(tmp_path):
    with pytest.raises(R.RatingsFileError, match="empty"):
        R.load_ratings(write(tmp_path, [""]))
    with pytest.raises(R.RatingsFileError, match="line 1: no ratings"):
        R.load_ratings(write(tmp_path, fixture_lines()[:1]))
    with pytest.raises(R.RatingsFileError, match="no such file"):
        R.load_ratings(str(tmp_path / "nope.csv"))


def test_extra_fields(tmp_path):
    lines = fixture_lines()
    lines[11] += ",oops"
    expect_error(write(tmp_path, lines), 12, "(row)", "7 fields but the header has 6")


def test_missing_cell_is_an_error_naming_participant(tmp_path):
    lines = fixture_lines()
    del lines[33]  # file line 34: P02, stim_001 rated sadness
    e = expect_error(write(tmp_path, lines), 30, "rated", "participant 'P02'", "missing 1 rating(s)",
                     "on_incomplete='drop'")
    assert "stim_" in str(e)


def test_missing_cell_drop_policy_reports(tmp_path, caplog):
    lines = fixture_lines()
    del lines[33]
    df = R.load_ratings(write(tmp_path, lines), on_incomplete="drop")
    assert sorted(df["participant"].unique()) == ["P01", "P03"]
    assert list(df.attrs["dropped"]) == ["P02"]
    assert "missing 1 rating(s)" in df.attrs["dropped"]["P02"]
    assert "dropped participant 'P02'" in caplog.text
    a = R.analyze_study(df)
    assert a.dropped == df.attrs["dropped"]
    assert "Dropped participants" in R.summary_markdown(a)


def test_whole_stimulus_missing(tmp_path):
    lines = fixture_lines()
    lines = [l for i, l in enumerate(lines) if not (58 <= i + 1 <= 64)]  # P03's stim_001
    expect_error(write(tmp_path, lines), 58, "stimulus", "participant 'P03'", "did not rate 1 stimulus")


def test_duplicate_rating(tmp_path):
    lines = fixture_lines()
    lines.append(lines[20])  # P01 again; becomes file line 86
    expect_error(write(tmp_path, lines), 86, "rated", "twice (first on line 21)")
    df = R.load_ratings(write(tmp_path, lines), on_incomplete="drop")
    assert "P01" in df.attrs["dropped"]


def test_inconsistent_stimulus_without_manifest(tmp_path):
    expect_error(edit(tmp_path, 31, "condition", "borfeo"), 31, "condition",
                 "stimulus 'stim_001' has condition 'borfeo' here but 'prototype' on line 2")


def test_manifest_checks(tmp_path):
    expect_error(edit(tmp_path, 12, "stimulus", "stim_999"), 12, "stimulus", "unknown stimulus 'stim_999'",
                 manifest=MANIFEST)
    expect_error(edit(tmp_path, 3, "condition", "borfeo"), 3, "condition", "disagrees with", manifest=MANIFEST)
    expect_error(edit(tmp_path, 3, "target", "fear"), 3, "target", "disagrees with", manifest=MANIFEST)


def test_manifest_stimulus_never_rated(tmp_path):
    m = pd.read_csv(MANIFEST)
    m.loc[len(m)] = ["stim_005", "borfeo", "sadness", 0.5]
    mp = tmp_path / "m.csv"
    m.to_csv(mp, index=False)
    expect_error(RATINGS, None, "stimulus", "never rated: 'stim_005'", manifest=str(mp))


def test_bad_manifest(tmp_path):
    mp = tmp_path / "m.csv"
    mp.write_text("stimulus,condition,target,machine_score\nstim_001,prototype,sadness,x\n")
    with pytest.raises(R.RatingsFileError) as ei:
        R.load_manifest(str(mp))
    assert ei.value.line == 2 and ei.value.column == "machine_score"
    mp.write_text("stimulus,condition\nstim_001,prototype\n")
    with pytest.raises(R.RatingsFileError, match="missing column.*'target'"):
        R.load_manifest(str(mp))


def test_survey_export_without_condition_and_target_uses_manifest(tmp_path):
    df = pd.read_csv(RATINGS).drop(columns=["condition", "target"])
    p = tmp_path / "survey.csv"
    df.to_csv(p, index=False)
    with pytest.raises(R.RatingsFileError, match="missing column"):
        R.load_ratings(str(p))
    got = R.load_ratings(str(p), manifest=MANIFEST)
    ref = R.load_ratings(RATINGS)
    pd.testing.assert_frame_equal(got.drop(columns="line"), ref.drop(columns="line"), check_dtype=False)


def test_unbalanced_design(tmp_path):
    lines = [l for l in fixture_lines() if "stim_004" not in l]  # no borfeo happiness
    expect_error(write(tmp_path, lines), None, "target", "only prototype: happiness")


def test_validate_dataframe_rows_numbered_like_csv():
    df = pd.read_csv(RATINGS)
    df.loc[9, "rating"] = 11
    with pytest.raises(R.RatingsFileError) as ei:
        R.validate_ratings(df)
    assert ei.value.line == 11 and ei.value.column == "rating"


# --- cells ---------------------------------------------------------------------

def test_cells_average_photos_and_normalize():
    st = S.simulate_study(n_participants=4, photos_per_cell=3, emotions=["anger", "fear"], seed=3)
    df = R.validate_ratings(st.ratings)
    cells = R.target_cells(df)
    assert len(cells) == 4 * 2 * 2
    one = cells.iloc[0]
    sel = df[(df.participant == one.participant) & (df.condition == one.condition) & (df.target == one.emotion)
             & (df.rated == df.target)]
    assert len(sel) == 3 and one.value == pytest.approx(sel.rating.mean())
    nc = R.normalized_cells(df)
    per = []
    for _stim, g in df[(df.participant == one.participant) & (df.condition == one.condition)
                      & (df.target == one.emotion)].groupby("stimulus"):
        per.append(g.loc[g.rated == g.target, "rating"].iloc[0] / g.rating.sum())
    assert nc.iloc[0].value == pytest.approx(np.mean(per))
    assert ((nc.value > 0) & (nc.value <= 1)).all()


# --- statistics ------------------------------------------------------------------

def agree(res):
    pg = res.table.set_index("Source")
    sm = res.statsmodels.set_index("Source")
    for src in R.SOURCES:
        assert pg.loc[src, "F"] == pytest.approx(sm.loc[src, "F"], abs=1e-6, rel=1e-6)
        assert abs(pg.loc[src, "p_unc"] - sm.loc[src, "p_unc"]) <= 1e-6
        assert pg.loc[src, "ddof1"] == sm.loc[src, "ddof1"] and pg.loc[src, "ddof2"] == sm.loc[src, "ddof2"]
    assert (res.agreement["abs_diff_p"] <= 1e-6).all()


def test_large_condition_effect_found_and_tools_agree():
    st = S.simulate_study(n_participants=20, photos_per_cell=1, condition_effect=1.5, seed=11)
    df = R.validate_ratings(st.ratings)
    for m in R.MEASURES:
        res = R.two_way_rm_anova(R.measure_cells(df, m), measure=m)
        agree(res)
        t = res.table.set_index("Source")
        assert list(t.index) == list(R.SOURCES)
        assert t.loc["condition", "p_unc"] < 0.001
        assert (t.loc["condition", "ddof1"], t.loc["condition", "ddof2"]) == (1, 19)
        assert (t.loc["emotion", "ddof1"], t.loc["emotion", "ddof2"]) == (6, 114)
        assert 0 < t.loc["condition", "np2"] < 1
        # partial eta squared from F and dfs
        f, d1, d2 = t.loc["condition", ["F", "ddof1", "ddof2"]]
        assert t.loc["condition", "np2"] == pytest.approx(f * d1 / (f * d1 + d2), rel=1e-6)
        assert t.loc["condition", "MS"] == pytest.approx(t.loc["condition", "SS"] / d1)


def test_interaction_and_simple_effects():
    st = S.simulate_study(n_participants=24, photos_per_cell=2, interaction_effects={"fear": 2.5}, seed=5)
    df = R.validate_ratings(st.ratings)
    cells = R.target_cells(df)
    res = R.two_way_rm_anova(cells)
    agree(res)
    assert res.row("condition * emotion")["p_unc"] < 0.001
    se = R.simple_effects(cells, padjust="holm").set_index("emotion")
    assert list(se.index) == list(EMOTIONS)
    assert se.loc["fear", "significant"] and se.loc["fear", "mean_diff"] > 1.5 and se.loc["fear", "T"] > 0
    assert (se["p_corr"] >= se["p_unc"] - 1e-15).all()
    bonf = R.simple_effects(cells, padjust="bonferroni").set_index("emotion")
    np.testing.assert_allclose(bonf["p_corr"], np.minimum(1, 7 * bonf["p_unc"]))
    assert se.loc["fear", "ci95_low"] > 0
    with pytest.raises(ValueError):
        R.simple_effects(cells, padjust="fdr")


def test_tool_disagreement_is_detected(monkeypatch):
    st = S.simulate_study(n_participants=6, photos_per_cell=1, emotions=["anger", "fear"], seed=2)
    cells = R.target_cells(R.validate_ratings(st.ratings))
    real = R.statsmodels_rm_anova

    def off(c):
        t = real(c)
        t.loc[0, "F"] += 1e-3
        return t
    from borfeo_ros.analysis.studies import ratings_stats  # where two_way_rm_anova looks it up
    monkeypatch.setattr(ratings_stats, "statsmodels_rm_anova", off)
    with pytest.raises(R.AnalysisError, match="disagree"):
        R.two_way_rm_anova(cells)


def test_correlation_machine_vs_human():
    st = S.simulate_study(n_participants=15, photos_per_cell=4, condition_effect=0.5, stimulus_sd=0.6, seed=9)
    df = R.validate_ratings(st.ratings, manifest=st.manifest)
    stim = R.stimulus_means(df, st.manifest)
    assert len(stim) == 7 * 2 * 4 and stim["machine_score"].notna().all()
    c = R.machine_human_correlation(stim).set_index("emotion")
    assert list(c.index) == list(EMOTIONS) + ["all"]
    assert (c.loc[list(EMOTIONS), "n"] == 8).all() and c.loc["all", "n"] == 56
    assert c.loc["all", "r"] > 0.5 and c.loc["all", "p_val"] < 0.001
    assert c.loc["all", "ci95_low"] <= c.loc["all", "r"] <= c.loc["all", "ci95_high"]
    assert (c.loc[list(EMOTIONS), "r"] > 0).mean() >= 6 / 7


def test_correlation_few_points_is_nan():
    stim = pd.DataFrame(dict(stimulus=["a", "b"], condition=["prototype", "borfeo"], target=["fear", "fear"],
                             mean_target=[2.0, 3.0], mean_normalized=[0.2, 0.3], machine_score=[0.1, 0.4]))
    c = R.machine_human_correlation(stim).set_index("emotion")
    assert c.loc["fear", "n"] == 2 and np.isnan(c.loc["fear", "r"])


@pytest.mark.parametrize("n", [1, 2])
def test_the_tests_need_two_degrees_of_freedom_of_error(n):
    st = S.simulate_study(n_participants=n, photos_per_cell=1, emotions=["anger", "fear"], seed=2)
    cells = R.target_cells(R.validate_ratings(st.ratings))
    for test in (R.two_way_rm_anova, R.simple_effects):
        with pytest.raises(R.TooFewParticipants, match="%d degrees? of freedom of error.*at least 3 participants"
                           % (n - 1)):
            test(cells)


def small_study(tmp_path, n, seed=3):
    """A study of ``n`` participants written as ratings.csv and manifest.csv; returns the CLI's arguments."""
    st = S.simulate_study(n_participants=n, photos_per_cell=1, emotions=["sadness", "fear", "happiness"],
                          condition_effect=0.5, seed=seed)
    st.ratings.to_csv(str(tmp_path / "ratings.csv"), index=False)
    st.manifest.to_csv(str(tmp_path / "manifest.csv"), index=False)
    return [str(tmp_path / "ratings.csv"), "-m", str(tmp_path / "manifest.csv"), "-o", str(tmp_path / "out"),
            "--no-plots"]


def test_two_participants_refuse_the_tests_in_words_and_write_the_rest(tmp_path, capsys):
    """Two participants made pingouin and statsmodels disagree (F nan against 1.5) and nothing was written."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "anova_target.csv").write_text("Source,F\ncondition,99\n")       # an earlier, larger study's
    assert R.main(small_study(tmp_path, 2)) == 0
    said = capsys.readouterr().out
    for name, test in (("anova_target", "The RM-ANOVA of the target ratings"),
                       ("simple_effects_normalized", "The paired t-test of condition within each emotion "
                                                     "(normalized ratings)"),
                       ("mixed_target", "The linear mixed model of the target ratings")):
        sentence = (out / (name + ".md")).read_text().strip()
        assert sentence.startswith(test + " is not computed: 2 participants leave 1 degree of freedom of error")
        assert sentence in said and sentence in (out / "summary.md").read_text()
    assert not (out / "anova_target.csv").exists() and not (out / "anova_target_check.csv").exists()
    for kept in ("recognition.csv", "cell_means_target.csv", "stimuli.csv", "power.csv", "icc.csv"):
        assert (out / kept).exists(), kept


def test_a_small_sample_is_said_beside_every_p_value(tmp_path, capsys):
    assert R.main(small_study(tmp_path, 3) + ["--no-mixed"]) == 0
    warning = "n = 3: too few participants for this test to mean much"
    said = capsys.readouterr().out
    assert "condition F(1,2)" in said and warning in said
    summary = (tmp_path / "out" / "summary.md").read_text()
    f_lines = [line for line in summary.splitlines() if line.startswith("- condition: F(1, 2)")]
    assert len(f_lines) == 2 and all(warning in line for line in f_lines)
    for name in ("anova_target", "simple_effects_target", "anova_normalized"):
        assert warning in (tmp_path / "out" / (name + ".md")).read_text()


def test_ten_participants_are_enough_for_no_warning(tmp_path, capsys):
    assert R.main(small_study(tmp_path, R.FEW_PARTICIPANTS) + ["--no-mixed"]) == 0
    assert "too few participants" not in capsys.readouterr().out
    assert "too few participants" not in (tmp_path / "out" / "summary.md").read_text()


def test_a_design_without_error_variance_is_not_tested():
    """Every participant rates alike up to an offset: pingouin said F = inf, statsmodels -1.7e30."""
    st = S.simulate_study(n_participants=4, photos_per_cell=1, emotions=["sadness", "fear"], seed=3)
    first = st.ratings[st.ratings["participant"] == st.ratings["participant"].iloc[0]]
    alike = pd.concat([first.assign(participant=p, rating=np.clip(first["rating"] + k % 2, 1, 7))
                       for k, p in enumerate(sorted(st.ratings["participant"].unique()))], ignore_index=True)
    cells = R.target_cells(R.validate_ratings(alike))
    res = R.two_way_rm_anova(cells)
    assert set(res.untested) == set(R.SOURCES)
    assert "every participant's borfeo - prototype difference is the same" in res.untested["condition"]
    assert res.table["F"].isna().all() and res.table["p_unc"].isna().all()
    se = R.simple_effects(cells)
    assert se["p_unc"].isna().all() and not se["significant"].any()
    assert se["note"].str.startswith("not tested").all()


# --- report and command line -----------------------------------------------------

def test_report_files(tmp_path):
    st = S.simulate_study(n_participants=6, photos_per_cell=1, emotions=["happiness", "sadness", "fear"],
                          condition_effect=1.0, stimulus_sd=0.3, seed=4)
    df = R.validate_ratings(st.ratings, manifest=st.manifest)
    a = R.analyze_study(df, st.manifest)
    written = R.write_report(a, str(tmp_path / "out"))
    names = {os.path.basename(p) for p in written}
    for m in R.MEASURES:
        for stem in ("anova_%s" % m, "simple_effects_%s" % m, "cell_means_%s" % m, "correlation_%s" % m):
            assert stem + ".csv" in names and stem + ".md" in names
        assert "means_%s.png" % m in names and "correlation_%s.png" % m in names
    for p in written:
        if p.endswith(".png"):
            with open(p, "rb") as f:
                assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "F(1, 5)" in summary and "partial eta sq." in summary and "Holm" in summary
    back = pd.read_csv(tmp_path / "out" / "anova_target.csv")
    assert list(back["Source"]) == list(R.SOURCES)
    assert R.to_markdown(pd.DataFrame({"a": [1.23456, np.nan], "b": ["x|y", "z"]})).splitlines()[2] == \
        "| 1.235 | x\\|y |"


def test_cli_main(tmp_path, capsys):
    out = tmp_path / "out"
    assert R.main([RATINGS, "-m", MANIFEST, "-o", str(out), "--no-plots"]) == 0
    assert (out / "summary.md").exists() and (out / "correlation_target.csv").exists()
    assert "condition F(1,2)" in capsys.readouterr().out
    bad = edit(tmp_path, 5, "rating", "9")
    assert R.main([bad, "-o", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err
    assert "line 5, column 'rating'" in err


@pytest.mark.slow
def test_script_runs_from_the_source_tree(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    script = os.path.join(REPO, "scripts", "analyze_ratings")
    assert os.access(script, os.X_OK)
    with open(script) as f:
        assert f.readline().strip() == "#!/usr/bin/env python3"
    r = subprocess.run([sys.executable, script, "--demo", str(tmp_path / "demo"), "--no-plots", "--no-mixed",
                        "__name:=x"],
                       cwd=str(tmp_path), env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "demo" / "analysis" / "summary.md").exists()
    assert "40 participants" in r.stdout
