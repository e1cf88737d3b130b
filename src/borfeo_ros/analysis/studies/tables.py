"""Tables as GitHub Markdown (numbers to a few significant digits)."""

import math

import numpy as np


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
