"""Reading a rating study's files: the long-format ratings CSV and the stimulus manifest.

:func:`load_ratings` / :func:`validate_ratings` check every value and the
design (every participant rates every stimulus on all seven emotions once);
:func:`load_manifest` reads the exporter's key.  Errors are
:class:`RatingsFileError`, naming file, line and column.  See
docs/analysis.md ("Ratings file").  No ROS here.
"""

import csv
import io
import logging
import math
from typing import Dict, List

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
    for line, _participant, stim, cond, target, _rated, _value in rows:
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
    for line, part, stim, _cond, _target, rated, _value in rows:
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
