"""Analysis of a human-rating study: prototype vs BORFEO facial expressions.

Participants rate photos of the robot (stimuli) on a 1..7 scale for each of
the seven emotions.  This module

* loads and validates the long-format ratings CSV (:func:`load_ratings`) and
  the stimulus manifest written by the exporter (:func:`load_manifest`);
* reduces the ratings to one value per participant x condition x emotion
  cell: the *target* rating (the rating of the photo's target emotion) or the
  *normalized* rating (target rating / sum of the seven ratings of the photo),
  each averaged over the photos of the cell;
* runs the two-way repeated-measures ANOVA condition (prototype, borfeo) x
  emotion with pingouin, cross-checked against statsmodels ``AnovaRM``
  (:func:`two_way_rm_anova`);
* follows up with simple main effects of condition per emotion (paired
  t-tests, Holm- or Bonferroni-corrected; :func:`simple_effects`);
* correlates the machine score of each stimulus with its mean human rating,
  per target emotion (:func:`machine_human_correlation`);
* writes everything (CSV + Markdown tables, PNG plots, summary.md) to a
  folder (:func:`write_report`); :func:`main` is the ``analyze_ratings``
  command line.

No ROS here: this runs on any machine with the Python requirements.
"""

import argparse
import csv
import io
import logging
import math
import os
import sys
import warnings
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np
import pandas as pd

from borfeo_ros.emotions import EMOTIONS

LOG = logging.getLogger(__name__)

CONDITIONS = ("prototype", "borfeo")
RATING_MIN = 1
RATING_MAX = 7
RATINGS_COLUMNS = ("participant", "stimulus", "condition", "target", "rated", "rating")
MANIFEST_REQUIRED = ("stimulus", "condition", "target")
INCOMPLETE_POLICIES = ("error", "drop")
PADJUST_METHODS = ("holm", "bonferroni")
MEASURES = ("target", "normalized")
MEASURE_TITLES = {
    "target": "target-emotion rating (1-7)",
    "normalized": "normalized target rating (target / sum of the 7 ratings)",
}
AGREEMENT_TOL = 1e-6
MAX_LISTED_PROBLEMS = 10


class RatingsFileError(ValueError):
    """A ratings (or manifest) file is malformed.

    ``path``, ``line`` (1-based line of the file; 1 is the header) and
    ``column`` locate the first problem; ``problems`` lists all found as
    ``(line, column, message)``.  The message names them too.
    """

    def __init__(self, message, path=None, line=None, column=None, problems=None):
        super().__init__(message)
        self.path = path
        self.line = line
        self.column = column
        self.problems = list(problems or [])


class AnalysisError(RuntimeError):
    """The data cannot be analysed as asked (design, disagreement of tools)."""


# --------------------------------------------------------------------------
# Reading CSV files with line numbers
# --------------------------------------------------------------------------

def _source_name(path):
    return str(path)


def _read_csv(path):
    """Header (lower-cased names) and records ``(line, [fields])`` of a CSV.

    Line numbers are those of the file (a record spanning several physical
    lines gets its first one).  Blank lines and rows of only empty fields are
    skipped.  The delimiter is ',' unless the header has none and has ';' or
    a tab (spreadsheets in some locales write ';').
    """
    src = _source_name(path)
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            text = f.read()
    except FileNotFoundError:
        raise RatingsFileError("%s: no such file" % src, path=src) from None
    except IsADirectoryError:
        raise RatingsFileError("%s: is a directory, expected a CSV file" % src, path=src) from None
    except UnicodeDecodeError as e:
        raise RatingsFileError("%s: not UTF-8 text (%s)" % (src, e), path=src) from None
    if not text.strip():
        raise RatingsFileError("%s: line 1: the file is empty (expected a CSV header)" % src,
                               path=src, line=1)
    first = next(line for line in text.splitlines() if line.strip())
    delimiter = ","
    if "," not in first:
        if ";" in first:
            delimiter = ";"
        elif "\t" in first:
            delimiter = "\t"
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter)
    header, header_line, records = None, None, []
    prev = 0
    try:
        for row in reader:
            start, prev = prev + 1, reader.line_num
            if not row or all(not cell.strip() for cell in row):
                continue
            if header is None:
                header, header_line = [c.strip().lower() for c in row], start
            else:
                records.append((start, row))
    except csv.Error as e:
        raise RatingsFileError("%s: line %d: unreadable CSV (%s)" % (src, prev + 1, e),
                               path=src, line=prev + 1) from None
    return header, header_line, records


def _frame_records(df):
    """Header and records of a DataFrame, numbered like its CSV would be."""
    header = [str(c).strip().lower() for c in df.columns]
    records = []
    for i, row in enumerate(df.itertuples(index=False, name=None)):
        fields = []
        for v in row:
            if v is None or (isinstance(v, float) and math.isnan(v)):
                fields.append("")
            else:
                fields.append(str(v))
        records.append((i + 2, fields))
    return header, 1, records


def _check_header(header, header_line, required, src, optional=()):
    dup = sorted({c for c in header if c and header.count(c) > 1})
    if dup:
        raise RatingsFileError(
            "%s: line %d (header): duplicate column(s) %s" % (src, header_line, ", ".join(map(repr, dup))),
            path=src, line=header_line, column=dup[0])
    missing = [c for c in required if c not in header and c not in optional]
    if missing:
        raise RatingsFileError(
            "%s: line %d (header): missing column(s) %s; found %s; required %s"
            % (src, header_line, ", ".join(map(repr, missing)),
               ", ".join(map(repr, header)) or "none", ", ".join(required)),
            path=src, line=header_line, column=missing[0])


def _fields(header, row, line, src, problems):
    """Row as a dict; extra non-empty fields are a problem."""
    if len(row) > len(header) and any(c.strip() for c in row[len(header):]):
        problems.append((line, "(row)", "has %d fields but the header has %d" % (len(row), len(header))))
    values = list(row[:len(header)]) + [""] * max(0, len(header) - len(row))
    return dict(zip(header, values))


def _raise_problems(src, problems, what="problem"):
    if not problems:
        return
    line, column, _ = problems[0]
    shown = ["  line %s, column '%s': %s" % p for p in problems[:MAX_LISTED_PROBLEMS]]
    more = len(problems) - MAX_LISTED_PROBLEMS
    head = "%s: line %s, column '%s': %s" % (src, line, column, problems[0][2])
    if len(problems) > 1:
        head += "\n%d %ss in total:\n%s" % (len(problems), what, "\n".join(shown))
        if more > 0:
            head += "\n  ... and %d more" % more
    raise RatingsFileError(head, path=src, line=line, column=column, problems=problems)


def _label(value, allowed, column, line, problems):
    v = value.strip().lower()
    if not v:
        problems.append((line, column, "empty; expected one of %s" % ", ".join(allowed)))
        return None
    if v not in allowed:
        problems.append((line, column, "unknown %s %r; expected one of %s"
                         % (column, value.strip(), ", ".join(allowed))))
        return None
    return v


def _rating(value, line, problems):
    v = value.strip()
    if not v:
        problems.append((line, "rating", "empty; expected an integer %d..%d" % (RATING_MIN, RATING_MAX)))
        return None
    try:
        r = int(v)
    except ValueError:
        try:
            f = float(v)
        except ValueError:
            f = None
        if f is None or not math.isfinite(f) or not f.is_integer():
            problems.append((line, "rating", "%r is not an integer rating %d..%d" % (v, RATING_MIN, RATING_MAX)))
            return None
        r = int(f)
    if not RATING_MIN <= r <= RATING_MAX:
        problems.append((line, "rating", "%r is outside %d..%d" % (v, RATING_MIN, RATING_MAX)))
        return None
    return r


def _ident(value, column, line, problems):
    v = value.strip()
    if not v:
        problems.append((line, column, "empty %s" % column))
        return None
    return v


# --------------------------------------------------------------------------
# Manifest
# --------------------------------------------------------------------------

def load_manifest(source):
    """Load and check a stimulus manifest (path to ``manifest.csv`` or a DataFrame).

    Required columns: stimulus, condition, target; optional machine_score
    (the scorer's score of the target emotion; empty = unknown).  Other
    columns are kept as text.  Returns a DataFrame indexed by nothing, one row
    per stimulus, with ``machine_score`` as float (NaN when unknown) and a
    ``line`` column.  Raises :class:`RatingsFileError` naming line and column.
    """
    if isinstance(source, pd.DataFrame):
        src = "<manifest>"
        header, header_line, records = _frame_records(source)
    else:
        src = _source_name(source)
        header, header_line, records = _read_csv(source)
    _check_header(header, header_line, MANIFEST_REQUIRED, src)
    problems, rows, seen = [], [], {}
    for line, raw in records:
        d = _fields(header, raw, line, src, problems)
        stim = _ident(d["stimulus"], "stimulus", line, problems)
        cond = _label(d["condition"], CONDITIONS, "condition", line, problems)
        target = _label(d["target"], EMOTIONS, "target", line, problems)
        score = float("nan")
        if "machine_score" in d and d["machine_score"].strip():
            try:
                score = float(d["machine_score"])
            except ValueError:
                problems.append((line, "machine_score", "%r is not a number" % d["machine_score"].strip()))
            else:
                if not math.isfinite(score):
                    problems.append((line, "machine_score", "%r is not a finite number" % d["machine_score"]))
        if stim is not None:
            if stim in seen:
                problems.append((line, "stimulus", "stimulus %r listed twice (first on line %d)" % (stim, seen[stim])))
            seen.setdefault(stim, line)
        row = {k: v.strip() for k, v in d.items() if k}
        row.update(stimulus=stim, condition=cond, target=target, machine_score=score, line=line)
        rows.append(row)
    _raise_problems(src, problems)
    if not rows:
        raise RatingsFileError("%s: no stimuli listed" % src, path=src, line=header_line)
    df = pd.DataFrame(rows)
    df["machine_score"] = df["machine_score"].astype(float)
    df.attrs["source"] = src
    return df


# --------------------------------------------------------------------------
# Ratings
# --------------------------------------------------------------------------

def load_ratings(path, manifest=None, on_incomplete="error"):
    """Load and validate a long-format ratings CSV.

    Columns: participant, stimulus, condition (prototype|borfeo), target
    (target emotion), rated (rated emotion), rating (integer 1..7); extra
    columns are ignored.  Labels are matched case-insensitively (stripped,
    lower-cased).  When ``manifest`` (path or DataFrame from
    :func:`load_manifest`) is given, every stimulus must be in it, condition
    and target must agree with it, and the condition/target columns may be
    left out (they are then taken from the manifest: a survey tool only knows
    participant, stimulus, rated, rating).

    Every participant must rate every stimulus (those of the manifest, or
    all stimuli in the file) on all seven emotions exactly once.  With
    ``on_incomplete="error"`` (default) a participant with missing or
    duplicate cells is an error; with ``"drop"`` that participant is left
    out, logged as a warning and listed in ``df.attrs["dropped"]``
    (participant -> reason).  Malformed values are always an error.

    Raises :class:`RatingsFileError` whose message names the file line
    (1-based, the header is line 1) and the column.
    Returns a DataFrame with the six columns plus ``line``.
    """
    src = _source_name(path)
    header, header_line, records = _read_csv(path)
    return _validate(header, header_line, records, src, manifest, on_incomplete)


def validate_ratings(df, manifest=None, on_incomplete="error", source="<ratings>"):
    """:func:`load_ratings` for an in-memory DataFrame (rows numbered as in its CSV)."""
    header, header_line, records = _frame_records(df)
    return _validate(header, header_line, records, source, manifest, on_incomplete)


def _validate(header, header_line, records, src, manifest, on_incomplete):
    if on_incomplete not in INCOMPLETE_POLICIES:
        raise ValueError("on_incomplete must be one of %s, not %r" % (", ".join(INCOMPLETE_POLICIES), on_incomplete))
    if manifest is not None and not isinstance(manifest, pd.DataFrame):
        manifest = load_manifest(manifest)
    elif manifest is not None and "line" not in manifest.columns:
        manifest = load_manifest(manifest)
    optional = ("condition", "target") if manifest is not None else ()
    _check_header(header, header_line, RATINGS_COLUMNS, src, optional=optional)
    key = None
    if manifest is not None:
        key = {r.stimulus: (r.condition, r.target) for r in manifest.itertuples()}
        msrc = manifest.attrs.get("source", "the manifest")

    problems, rows = [], []
    for line, raw in records:
        d = _fields(header, raw, line, src, problems)
        part = _ident(d["participant"], "participant", line, problems)
        stim = _ident(d["stimulus"], "stimulus", line, problems)
        cond = _label(d["condition"], CONDITIONS, "condition", line, problems) if "condition" in d else None
        target = _label(d["target"], EMOTIONS, "target", line, problems) if "target" in d else None
        rated = _label(d["rated"], EMOTIONS, "rated", line, problems)
        rating = _rating(d["rating"], line, problems)
        if key is not None and stim is not None:
            if stim not in key:
                problems.append((line, "stimulus", "unknown stimulus %r (not in %s)" % (stim, msrc)))
            else:
                mcond, mtarget = key[stim]
                if "condition" not in d:
                    cond = mcond
                elif cond is not None and cond != mcond:
                    problems.append((line, "condition", "condition %r of stimulus %r disagrees with %s (%r)"
                                     % (cond, stim, msrc, mcond)))
                if "target" not in d:
                    target = mtarget
                elif target is not None and target != mtarget:
                    problems.append((line, "target", "target %r of stimulus %r disagrees with %s (%r)"
                                     % (target, stim, msrc, mtarget)))
        rows.append((line, part, stim, cond, target, rated, rating))
    _raise_problems(src, problems)
    if not rows:
        raise RatingsFileError("%s: line %d: no ratings after the header" % (src, header_line),
                               path=src, line=header_line)

    # Each stimulus has one condition and one target throughout the file.
    first = {}
    for line, part, stim, cond, target, rated, rating in rows:
        if stim not in first:
            first[stim] = (line, cond, target)
            continue
        fline, fcond, ftarget = first[stim]
        if cond != fcond:
            problems.append((line, "condition", "stimulus %r has condition %r here but %r on line %d"
                             % (stim, cond, fcond, fline)))
        elif target != ftarget:
            problems.append((line, "target", "stimulus %r has target %r here but %r on line %d"
                             % (stim, target, ftarget, fline)))
    _raise_problems(src, problems)

    # The design: which stimuli everyone must rate.
    if manifest is not None:
        design = {r.stimulus: (r.condition, r.target, r.line) for r in manifest.itertuples()}
        unrated = [s for s in design if s not in first]
        if unrated:
            raise RatingsFileError(
                "%s: column 'stimulus': %d stimulus/stimuli of %s never rated: %s"
                % (src, len(unrated), msrc, ", ".join(map(repr, unrated[:MAX_LISTED_PROBLEMS]))),
                path=src, column="stimulus")
    else:
        design = {s: (c, t, l) for s, (l, c, t) in first.items()}
    targets = {c: sorted({t for (cc, t, _) in design.values() if cc == c}, key=EMOTIONS.index)
               for c in CONDITIONS}
    for c in CONDITIONS:
        if not targets[c]:
            raise RatingsFileError("%s: column 'condition': no stimuli of condition %r; both %s are needed"
                                   % (src, c, " and ".join(CONDITIONS)), path=src, column="condition")
    if targets["prototype"] != targets["borfeo"]:
        only = {c: [t for t in targets[c] if t not in targets[o]]
                for c, o in (("prototype", "borfeo"), ("borfeo", "prototype"))}
        raise RatingsFileError(
            "%s: column 'target': both conditions need the same target emotions; only prototype: %s; only borfeo: %s"
            % (src, ", ".join(only["prototype"]) or "-", ", ".join(only["borfeo"]) or "-"),
            path=src, column="target")

    # Completeness per participant: each stimulus x rated emotion exactly once.
    by_part: Dict[str, dict] = {}
    bad: Dict[str, List[tuple]] = {}
    for line, part, stim, cond, target, rated, rating in rows:
        cells = by_part.setdefault(part, {})
        k = (stim, rated)
        if k in cells:
            bad.setdefault(part, []).append(
                (line, "rated", "participant %r rated stimulus %r on %r twice (first on line %d)"
                 % (part, stim, rated, cells[k])))
        else:
            cells[k] = line
    for part, cells in by_part.items():
        lines = sorted(cells.values())
        missing = [(s, e) for s in design for e in EMOTIONS if (s, e) not in cells]
        if not missing:
            continue
        whole = [s for s in design if all((s, e) not in cells for e in EMOTIONS)]
        partial = [(s, e) for (s, e) in missing if s not in whole]
        span = "lines %d-%d" % (lines[0], lines[-1])
        if whole:
            bad.setdefault(part, []).append(
                (lines[0], "stimulus", "participant %r (%s) did not rate %d stimulus/stimuli: %s"
                 % (part, span, len(whole), ", ".join(map(repr, whole[:5])) + (" ..." if len(whole) > 5 else ""))))
        if partial:
            shown = ", ".join("%r on %r" % se for se in partial[:5]) + (" ..." if len(partial) > 5 else "")
            bad.setdefault(part, []).append(
                (lines[0], "rated", "participant %r (%s) is missing %d rating(s): stimulus %s"
                 % (part, span, len(partial), shown)))

    dropped = {}
    if bad:
        if on_incomplete == "error":
            probs = sorted((p for ps in bad.values() for p in ps), key=lambda p: p[0])
            try:
                _raise_problems(src, probs)
            except RatingsFileError as e:
                raise RatingsFileError(
                    str(e) + "\n(every participant must rate every stimulus on all 7 emotions once;"
                    " load with on_incomplete='drop' / --on-incomplete drop to leave such participants out)",
                    path=e.path, line=e.line, column=e.column, problems=e.problems) from None
        for part, ps in bad.items():
            dropped[part] = "; ".join("line %s, column '%s': %s" % p for p in ps)
            LOG.warning("%s: dropped participant %r: %s", src, part, dropped[part])
    kept = [r for r in rows if r[1] not in dropped]
    if not kept:
        raise RatingsFileError("%s: no complete participant left after dropping %d" % (src, len(dropped)),
                               path=src, column="participant")
    df = pd.DataFrame(kept, columns=["line", "participant", "stimulus", "condition", "target", "rated", "rating"])
    df = df[list(RATINGS_COLUMNS) + ["line"]]
    df["rating"] = df["rating"].astype("int64")
    df["line"] = df["line"].astype("int64")
    df.attrs["source"] = src
    df.attrs["dropped"] = dropped
    return df


# --------------------------------------------------------------------------
# Cells
# --------------------------------------------------------------------------

def _emotions_in(values):
    present = set(values)
    return [e for e in EMOTIONS if e in present]


def stimulus_scores(ratings):
    """Per participant x stimulus: condition, target, target_rating, rating_sum, normalized."""
    r = ratings
    tgt = r[r["rated"] == r["target"]].set_index(["participant", "stimulus"])["rating"]
    info = r.groupby(["participant", "stimulus"], sort=False).agg(
        condition=("condition", "first"), target=("target", "first"),
        rating_sum=("rating", "sum"), n_rated=("rating", "size"))
    out = info.join(tgt.rename("target_rating"), how="left").reset_index()
    out["target_rating"] = out["target_rating"].astype(float)
    out["rating_sum"] = out["rating_sum"].astype(float)
    out["normalized"] = out["target_rating"] / out["rating_sum"]
    return out[["participant", "stimulus", "condition", "target", "target_rating", "rating_sum", "normalized"]]


def _cells(scores, column):
    cells = (scores.groupby(["participant", "condition", "target"], sort=False)[column]
             .mean().reset_index().rename(columns={"target": "emotion", column: "value"}))
    cells["value"] = cells["value"].astype(float)
    emo = _emotions_in(cells["emotion"])
    order = {e: i for i, e in enumerate(emo)}
    cond = {c: i for i, c in enumerate(CONDITIONS)}
    cells = cells.assign(_c=cells["condition"].map(cond), _e=cells["emotion"].map(order))
    cells = cells.sort_values(["participant", "_c", "_e"], kind="stable").drop(columns=["_c", "_e"])
    return cells.reset_index(drop=True)


def target_cells(ratings):
    """participant, condition, emotion, value: mean target rating over the cell's photos."""
    return _cells(stimulus_scores(ratings), "target_rating")


def normalized_cells(ratings):
    """participant, condition, emotion, value: mean normalized rating over the cell's photos."""
    return _cells(stimulus_scores(ratings), "normalized")


def measure_cells(ratings, measure):
    if measure == "target":
        return target_cells(ratings)
    if measure == "normalized":
        return normalized_cells(ratings)
    raise ValueError("measure must be one of %s, not %r" % (", ".join(MEASURES), measure))


def _wide(cells):
    """Participants x (condition, emotion), complete; AnalysisError otherwise."""
    wide = cells.pivot_table(index="participant", columns=["condition", "emotion"], values="value",
                             aggfunc="mean")
    emo = _emotions_in(cells["emotion"])
    need = pd.MultiIndex.from_product([list(CONDITIONS), emo], names=["condition", "emotion"])
    missing = [c for c in need if c not in wide.columns]
    if missing:
        raise AnalysisError("no data for cell(s) %s" % ", ".join("%s/%s" % c for c in missing))
    wide = wide[need]
    incomplete = wide.index[wide.isna().any(axis=1)].tolist()
    if incomplete:
        raise AnalysisError("participant(s) %s lack cells; the RM-ANOVA needs complete data"
                            % ", ".join(map(str, incomplete)))
    return wide


def cell_summary(cells, confidence=0.95):
    """Per condition x emotion: n, mean, sd, sem and the t-based CI of the mean."""
    from scipy import stats
    rows = []
    for cond in CONDITIONS:
        for emo in _emotions_in(cells["emotion"]):
            v = cells.loc[(cells["condition"] == cond) & (cells["emotion"] == emo), "value"].to_numpy(float)
            n = len(v)
            mean = float(np.mean(v)) if n else float("nan")
            sd = float(np.std(v, ddof=1)) if n > 1 else float("nan")
            sem = float(stats.sem(v)) if n > 1 else float("nan")
            if n > 1 and sem > 0:
                lo, hi = stats.t.interval(confidence, n - 1, loc=mean, scale=sem)
            else:
                lo = hi = mean if n > 1 else float("nan")
            rows.append(dict(condition=cond, emotion=emo, n=n, mean=mean, sd=sd, sem=sem,
                             ci95_low=float(lo), ci95_high=float(hi)))
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# Two-way repeated-measures ANOVA
# --------------------------------------------------------------------------

_PG_RENAME = {"p-unc": "p_unc", "p-GG-corr": "p_GG_corr", "p-spher": "p_spher"}
ANOVA_COLUMNS = ["Source", "SS", "ddof1", "ddof2", "MS", "F", "p_unc", "p_GG_corr", "eps", "np2"]
SOURCES = ("condition", "emotion", "condition * emotion")


@dataclass
class AnovaResult:
    """Two-way RM-ANOVA condition x emotion.

    ``table``: pingouin's, columns Source, SS, ddof1 (NDF), ddof2 (DDF),
    MS, F, p_unc, p_GG_corr (Greenhouse-Geisser corrected p), eps, np2
    (partial eta squared).  ``statsmodels``: AnovaRM's Source, F, ddof1,
    ddof2, p_unc.  ``agreement``: both side by side with absolute
    differences; construction fails if they differ by more than ``tol``.
    """
    measure: str
    n_participants: int
    table: pd.DataFrame
    statsmodels: pd.DataFrame
    agreement: pd.DataFrame
    tol: float = AGREEMENT_TOL

    def row(self, source):
        return self.table.set_index("Source").loc[source]


def pingouin_rm_anova(cells):
    """pingouin's detailed two-way RM-ANOVA table of complete cells."""
    import pingouin as pg
    data = cells[["participant", "condition", "emotion", "value"]].copy()
    for c in ("participant", "condition", "emotion"):
        data[c] = data[c].astype(str)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=FutureWarning)
        warnings.simplefilter("ignore", category=RuntimeWarning)  # 0/0 with no error variance
        aov = pg.rm_anova(data=data, dv="value", within=["condition", "emotion"], subject="participant",
                          detailed=True, effsize="np2")
    aov = aov.rename(columns=_PG_RENAME)
    cols = [c for c in ANOVA_COLUMNS if c in aov.columns]
    aov = aov[cols].copy()
    aov["Source"] = aov["Source"].astype(str).str.replace(":", " * ", regex=False)
    for c in cols[1:]:
        aov[c] = pd.to_numeric(aov[c], errors="coerce").astype(float)
    return aov.reset_index(drop=True)


def statsmodels_rm_anova(cells):
    """statsmodels AnovaRM table (Source, F, ddof1, ddof2, p_unc) of complete cells."""
    from statsmodels.stats.anova import AnovaRM
    data = cells[["participant", "condition", "emotion", "value"]].copy()
    for c in ("participant", "condition", "emotion"):
        data[c] = data[c].astype(str)
    data["value"] = data["value"].astype(float)
    res = AnovaRM(data, depvar="value", subject="participant", within=["condition", "emotion"]).fit()
    t = res.anova_table
    out = pd.DataFrame({
        "Source": [str(s).replace(":", " * ") for s in t.index],
        "F": t["F Value"].to_numpy(float),
        "ddof1": t["Num DF"].to_numpy(float),
        "ddof2": t["Den DF"].to_numpy(float),
        "p_unc": t["Pr > F"].to_numpy(float),
    })
    return out


def two_way_rm_anova(cells, measure="target", tol=AGREEMENT_TOL):
    """RM-ANOVA condition x emotion on cells (participant, condition, emotion, value).

    Computed with pingouin ``rm_anova`` and with statsmodels ``AnovaRM``;
    raises :class:`AnalysisError` when their F or p differ by more than
    ``tol`` (F relative to max(1, |F|)).
    """
    wide = _wide(cells)
    n = len(wide)
    n_emo = len(_emotions_in(cells["emotion"]))
    if n < 2:
        raise AnalysisError("the RM-ANOVA needs at least 2 participants, got %d" % n)
    if n_emo < 2:
        raise AnalysisError("the two-way RM-ANOVA needs at least 2 target emotions, got %d" % n_emo)
    pg_t = pingouin_rm_anova(cells)
    sm_t = statsmodels_rm_anova(cells)
    a = pg_t[["Source", "F", "p_unc", "ddof1", "ddof2"]].merge(
        sm_t, on="Source", how="outer", suffixes=("_pingouin", "_statsmodels"))
    a["abs_diff_F"] = (a["F_pingouin"] - a["F_statsmodels"]).abs()
    a["abs_diff_p"] = (a["p_unc_pingouin"] - a["p_unc_statsmodels"]).abs()
    bad = []
    for r in a.itertuples():
        both_nan_F = math.isnan(r.F_pingouin) and math.isnan(r.F_statsmodels)
        both_nan_p = math.isnan(r.p_unc_pingouin) and math.isnan(r.p_unc_statsmodels)
        # zero error variance: pingouin says inf, statsmodels ~1e15; both mean "infinite"
        both_inf_F = all(not math.isfinite(f) or abs(f) > 1e10 for f in (r.F_pingouin, r.F_statsmodels)) \
            and not (math.isnan(r.F_pingouin) or math.isnan(r.F_statsmodels))
        okF = both_nan_F or both_inf_F or r.abs_diff_F <= tol * max(1.0, abs(r.F_statsmodels))
        okp = both_nan_p or r.abs_diff_p <= tol
        okdf = r.ddof1_pingouin == r.ddof1_statsmodels and r.ddof2_pingouin == r.ddof2_statsmodels
        if not (okF and okp and okdf):
            bad.append(r.Source)
    if bad:
        raise AnalysisError("pingouin and statsmodels disagree on %s:\n%s" % (", ".join(bad), a.to_string()))
    a = a[["Source", "ddof1_pingouin", "ddof2_pingouin", "F_pingouin", "F_statsmodels", "abs_diff_F",
           "p_unc_pingouin", "p_unc_statsmodels", "abs_diff_p"]].rename(
        columns={"ddof1_pingouin": "ddof1", "ddof2_pingouin": "ddof2"})
    order = {s: i for i, s in enumerate(SOURCES)}
    a = a.sort_values("Source", key=lambda s: s.map(order)).reset_index(drop=True)
    return AnovaResult(measure=measure, n_participants=n, table=pg_t, statsmodels=sm_t, agreement=a, tol=tol)


# --------------------------------------------------------------------------
# Simple main effects, correlation
# --------------------------------------------------------------------------

def _float(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def simple_effects(cells, padjust="holm", alpha=0.05):
    """Simple main effect of condition within each emotion: paired t-tests.

    One row per emotion: n, mean_prototype, mean_borfeo, mean_diff
    (borfeo - prototype), T, dof, p_unc, p_corr (``padjust`` over the
    emotions: "holm" (default) or "bonferroni"), significant (p_corr <
    alpha), cohen_d, ci95_low/ci95_high (of the mean difference), BF10.
    """
    import pingouin as pg
    if padjust not in PADJUST_METHODS:
        raise ValueError("padjust must be one of %s, not %r" % (", ".join(PADJUST_METHODS), padjust))
    wide = _wide(cells)
    rows = []
    for emo in _emotions_in(cells["emotion"]):
        x = wide[("borfeo", emo)].to_numpy(float)
        y = wide[("prototype", emo)].to_numpy(float)
        row = dict(emotion=emo, n=len(x), mean_prototype=float(y.mean()), mean_borfeo=float(x.mean()),
                   mean_diff=float((x - y).mean()))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t = pg.ttest(x, y, paired=True).rename(columns={"p-val": "p_val", "CI95%": "CI95"}).iloc[0]
        ci = t.get("CI95")
        ci = list(ci) if ci is not None and np.ndim(ci) == 1 and len(ci) == 2 else [float("nan")] * 2
        row.update(T=_float(t["T"]), dof=_float(t["dof"]), p_unc=_float(t["p_val"]),
                   cohen_d=_float(t.get("cohen_d", t.get("cohen-d"))), ci95_low=_float(ci[0]),
                   ci95_high=_float(ci[1]), BF10=_float(t.get("BF10")))
        rows.append(row)
    out = pd.DataFrame(rows)
    p = out["p_unc"].to_numpy(float)
    corr = np.full(len(p), np.nan)
    ok = np.isfinite(p)
    if ok.any():
        _, corr[ok] = pg.multicomp(p[ok], alpha=alpha, method={"holm": "holm", "bonferroni": "bonf"}[padjust])
    out["p_corr"] = corr
    out["padjust"] = padjust
    out["significant"] = out["p_corr"] < alpha
    return out[["emotion", "n", "mean_prototype", "mean_borfeo", "mean_diff", "T", "dof", "p_unc", "p_corr",
                "padjust", "significant", "cohen_d", "ci95_low", "ci95_high", "BF10"]]


def stimulus_means(ratings, manifest=None):
    """Per stimulus: condition, target, n, mean/sd of target and normalized ratings, machine_score."""
    s = stimulus_scores(ratings)
    g = s.groupby("stimulus", sort=False)
    out = g.agg(condition=("condition", "first"), target=("target", "first"),
                n=("participant", "size"), mean_target=("target_rating", "mean"),
                sd_target=("target_rating", "std"), mean_normalized=("normalized", "mean"),
                sd_normalized=("normalized", "std")).reset_index()
    out["machine_score"] = np.nan
    if manifest is not None:
        if not isinstance(manifest, pd.DataFrame) or "line" not in manifest.columns:
            manifest = load_manifest(manifest)
        scores = manifest.set_index("stimulus")["machine_score"]
        out["machine_score"] = out["stimulus"].map(scores).astype(float)
    order = {e: i for i, e in enumerate(EMOTIONS)}
    cond = {c: i for i, c in enumerate(CONDITIONS)}
    out = out.assign(_e=out["target"].map(order), _c=out["condition"].map(cond))
    return out.sort_values(["_e", "_c", "stimulus"]).drop(columns=["_e", "_c"]).reset_index(drop=True)


def machine_human_correlation(stim_means, measure="target"):
    """Pearson r of machine score vs mean human rating over stimuli, per target emotion.

    ``stim_means`` from :func:`stimulus_means`; stimuli without a machine
    score are left out.  A last row "all" pools every emotion.  Columns:
    emotion, n, r, ci95_low, ci95_high, p_val, slope, intercept (of the
    least-squares line human = intercept + slope * machine).  With fewer than
    3 points (or no variation) r and p are NaN; the CI needs 4 points.
    """
    import pingouin as pg
    from scipy import stats
    col = {"target": "mean_target", "normalized": "mean_normalized"}[measure]
    d = stim_means[np.isfinite(stim_means["machine_score"].to_numpy(float))]
    groups = [(e, d[d["target"] == e]) for e in _emotions_in(stim_means["target"])] + [("all", d)]
    rows = []
    for emo, g in groups:
        x = g["machine_score"].to_numpy(float)
        y = g[col].to_numpy(float)
        row = dict(emotion=emo, n=len(x), r=np.nan, ci95_low=np.nan, ci95_high=np.nan, p_val=np.nan,
                   slope=np.nan, intercept=np.nan)
        if len(x) >= 3 and np.ptp(x) > 0 and np.ptp(y) > 0:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                c = pg.corr(x, y, method="pearson").rename(columns={"p-val": "p_val", "CI95%": "CI95"}).iloc[0]
                lr = stats.linregress(x, y)
            row.update(r=_float(c["r"]), p_val=_float(c["p_val"]), slope=float(lr.slope),
                       intercept=float(lr.intercept))
            if len(x) >= 4:
                ci = c.get("CI95")
                if ci is not None and np.ndim(ci) == 1 and len(ci) == 2:
                    row.update(ci95_low=_float(ci[0]), ci95_high=_float(ci[1]))
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# The whole study
# --------------------------------------------------------------------------

@dataclass
class StudyAnalysis:
    """Everything :func:`analyze_study` computes, keyed by measure ("target", "normalized")."""
    source: str
    participants: List[str]
    dropped: Dict[str, str]
    emotions: List[str]
    stimuli: pd.DataFrame
    cells: Dict[str, pd.DataFrame] = field(default_factory=dict)
    summary: Dict[str, pd.DataFrame] = field(default_factory=dict)
    anova: Dict[str, AnovaResult] = field(default_factory=dict)
    simple: Dict[str, pd.DataFrame] = field(default_factory=dict)
    correlation: Dict[str, Optional[pd.DataFrame]] = field(default_factory=dict)
    padjust: str = "holm"
    alpha: float = 0.05
    has_machine_scores: bool = False


def analyze_study(ratings, manifest=None, padjust="holm", alpha=0.05):
    """Run the whole analysis on validated ratings (from :func:`load_ratings`)."""
    if manifest is not None and (not isinstance(manifest, pd.DataFrame) or "line" not in manifest.columns):
        manifest = load_manifest(manifest)
    stim = stimulus_means(ratings, manifest)
    res = StudyAnalysis(source=ratings.attrs.get("source", "<ratings>"),
                        participants=sorted(ratings["participant"].unique().tolist()),
                        dropped=dict(ratings.attrs.get("dropped", {})),
                        emotions=_emotions_in(ratings["target"]), stimuli=stim,
                        padjust=padjust, alpha=alpha,
                        has_machine_scores=bool(np.isfinite(stim["machine_score"].to_numpy(float)).any()))
    for m in MEASURES:
        cells = measure_cells(ratings, m)
        res.cells[m] = cells
        res.summary[m] = cell_summary(cells)
        res.anova[m] = two_way_rm_anova(cells, measure=m)
        res.simple[m] = simple_effects(cells, padjust=padjust, alpha=alpha)
        res.correlation[m] = machine_human_correlation(stim, m) if res.has_machine_scores else None
    return res


def _fmt(v, digits=4):
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        if math.isnan(v):
            return ""
        if float(v).is_integer() and abs(v) < 1e6:
            return str(int(v))
        return "%.*g" % (digits, v)
    return str(v).replace("|", "\\|")


def to_markdown(df, digits=4):
    """A DataFrame as a GitHub Markdown table (numbers to ``digits`` significant digits)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False, name=None):
        lines.append("| " + " | ".join(_fmt(v, digits) for v in row) + " |")
    return "\n".join(lines) + "\n"


_ANOVA_HEADERS = {"Source": "Source", "SS": "SS", "ddof1": "NDF", "ddof2": "DDF", "MS": "Mean squares",
                  "F": "F", "p_unc": "p-unc", "p_GG_corr": "p-GG-corr", "eps": "eps",
                  "np2": "partial eta sq."}


def _p(p):
    if not np.isfinite(p):
        return "n/a"
    return "< 0.001" if p < 0.001 else "= %.3f" % p


def write_report(analysis, out_dir, plots=True):
    """Write tables (CSV + Markdown), PNG plots and summary.md; returns the written paths."""
    os.makedirs(out_dir, exist_ok=True)
    written = []

    def table(df, name, md=True):
        p = os.path.join(out_dir, name + ".csv")
        df.to_csv(p, index=False)
        written.append(p)
        if md:
            p = os.path.join(out_dir, name + ".md")
            with open(p, "w") as f:
                f.write(to_markdown(df))
            written.append(p)

    a = analysis
    table(a.stimuli, "stimuli")
    for m in MEASURES:
        table(a.cells[m], "cells_%s" % m, md=False)
        table(a.summary[m], "cell_means_%s" % m)
        table(a.anova[m].table, "anova_%s" % m)
        table(a.anova[m].agreement, "anova_%s_check" % m)
        table(a.simple[m], "simple_effects_%s" % m)
        if a.correlation[m] is not None:
            table(a.correlation[m], "correlation_%s" % m)
    figs = {}
    if plots:
        from borfeo_ros.analysis import rating_plots
        for m in MEASURES:
            p = os.path.join(out_dir, "means_%s.png" % m)
            rating_plots.plot_cell_means(a.summary[m], p, ylabel=MEASURE_TITLES[m],
                                         ylim=(1, 7) if m == "target" else None)
            written.append(p)
            figs["means_" + m] = p
            if a.correlation[m] is not None:
                p = os.path.join(out_dir, "correlation_%s.png" % m)
                rating_plots.plot_correlation(a.stimuli, a.correlation[m], p, measure=m,
                                              ylabel="mean human " + MEASURE_TITLES[m])
                written.append(p)
                figs["correlation_" + m] = p
    p = os.path.join(out_dir, "summary.md")
    with open(p, "w") as f:
        f.write(summary_markdown(a, figs))
    written.append(p)
    return written


def summary_markdown(a, figs=None):
    """The human-readable summary (Markdown) of a :class:`StudyAnalysis`."""
    figs = figs or {}
    n_stim = a.stimuli.groupby("condition").size().to_dict()
    out = ["# Rating study analysis", "",
           "- ratings: `%s`" % a.source,
           "- participants analysed: %d" % len(a.participants),
           "- target emotions: %s" % ", ".join(a.emotions),
           "- stimuli: %s" % ", ".join("%d %s" % (n_stim.get(c, 0), c) for c in CONDITIONS),
           "- simple effects corrected with %s over %d emotions; alpha = %g"
           % (a.padjust.capitalize(), len(a.emotions), a.alpha)]
    if a.dropped:
        out += ["", "## Dropped participants (on_incomplete=drop)", ""]
        out += ["- `%s`: %s" % (p, why) for p, why in sorted(a.dropped.items())]
    for m in MEASURES:
        an = a.anova[m]
        t = an.table.rename(columns=_ANOVA_HEADERS)
        out += ["", "## %s" % MEASURE_TITLES[m].capitalize(), "",
                "Two-way repeated-measures ANOVA, condition (prototype, borfeo) x emotion "
                "(pingouin; F and p agree with statsmodels AnovaRM to %g):" % an.tol, "",
                to_markdown(t)]
        for r in an.table.itertuples():
            out.append("- %s: F(%d, %d) = %.2f, p %s, partial eta sq. = %.3f%s"
                       % (r.Source, r.ddof1, r.ddof2, r.F, _p(r.p_unc), r.np2,
                          "" if r.ddof1 == 1 or not hasattr(r, "p_GG_corr")
                          else " (Greenhouse-Geisser p %s)" % _p(r.p_GG_corr)))
        out += ["", "Simple main effects of condition per emotion (paired t-tests, borfeo - prototype):", "",
                to_markdown(a.simple[m][["emotion", "n", "mean_prototype", "mean_borfeo", "mean_diff", "T",
                                         "dof", "p_unc", "p_corr", "significant", "cohen_d"]])]
        out += ["Cell means with 95% CI (t-based, over participants):", "", to_markdown(a.summary[m])]
        if "means_" + m in figs:
            out += ["![means](%s)" % os.path.basename(figs["means_" + m]), ""]
        if a.correlation[m] is not None:
            out += ["Pearson correlation of machine score vs mean human rating, per target emotion:", "",
                    to_markdown(a.correlation[m])]
            if "correlation_" + m in figs:
                out += ["![correlation](%s)" % os.path.basename(figs["correlation_" + m]), ""]
    if not a.has_machine_scores:
        out += ["", "No machine scores (no manifest, or no `machine_score` values): correlation skipped."]
    return "\n".join(out) + "\n"


def run_analysis(ratings_path, out_dir, manifest_path=None, on_incomplete="error", padjust="holm",
                 alpha=0.05, plots=True):
    """Load, validate, analyse and write the report; returns the :class:`StudyAnalysis`."""
    manifest = load_manifest(manifest_path) if manifest_path else None
    ratings = load_ratings(ratings_path, manifest=manifest, on_incomplete=on_incomplete)
    analysis = analyze_study(ratings, manifest, padjust=padjust, alpha=alpha)
    write_report(analysis, out_dir, plots=plots)
    return analysis


def build_parser():
    p = argparse.ArgumentParser(
        prog="analyze_ratings",
        description="Analyse a prototype-vs-borfeo rating study: RM-ANOVA condition x emotion on target and "
                    "normalized ratings, simple effects, machine-vs-human correlation, plots.")
    p.add_argument("ratings", nargs="?", help="long-format ratings CSV (participant, stimulus, condition, "
                                              "target, rated, rating)")
    p.add_argument("-m", "--manifest", help="manifest.csv of the exported stimuli (checks stimuli, supplies "
                                            "condition/target if absent and the machine scores)")
    p.add_argument("-o", "--out", help="output folder (created)")
    p.add_argument("--on-incomplete", choices=INCOMPLETE_POLICIES, default="error",
                   help="participant with missing/duplicate ratings: error (default) or drop (reported)")
    p.add_argument("--padjust", choices=PADJUST_METHODS, default="holm",
                   help="correction of the simple-effect p-values over emotions (default holm)")
    p.add_argument("--alpha", type=float, default=0.05)
    p.add_argument("--no-plots", action="store_true", help="tables only")
    p.add_argument("--demo", metavar="DIR",
                   help="write a synthetic study (ratings.csv, manifest.csv) to DIR and analyse it into DIR/analysis")
    p.add_argument("--seed", type=int, default=0, help="seed of --demo")
    return p


def main(argv=None):
    """``analyze_ratings`` command line; returns the exit status (2: bad input file)."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s: %(message)s")
    if args.demo:
        from borfeo_ros.analysis import synthetic
        ratings_path, manifest_path = synthetic.write_demo(args.demo, seed=args.seed)
        out = args.out or os.path.join(args.demo, "analysis")
    else:
        if not args.ratings or not args.out:
            build_parser().error("RATINGS and --out are required (or --demo DIR)")
        ratings_path, manifest_path, out = args.ratings, args.manifest, args.out
    try:
        a = run_analysis(ratings_path, out, manifest_path=manifest_path, on_incomplete=args.on_incomplete,
                         padjust=args.padjust, alpha=args.alpha, plots=not args.no_plots)
    except RatingsFileError as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    except AnalysisError as e:
        print("error: %s" % e, file=sys.stderr)
        return 1
    for p, why in sorted(a.dropped.items()):
        print("dropped participant %s: %s" % (p, why), file=sys.stderr)
    t = a.anova["target"].table
    print("%d participants; target ratings: %s" % (len(a.participants), "; ".join(
        "%s F(%d,%d)=%.2f p=%.3g" % (r.Source, r.ddof1, r.ddof2, r.F, r.p_unc) for r in t.itertuples())))
    print("report: %s" % os.path.join(out, "summary.md"))
    return 0
