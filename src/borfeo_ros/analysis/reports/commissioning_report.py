"""The commissioning report: one self-contained HTML page (figures embedded as PNG).

At the top the table of figures and each faulty axis's flags in words; then per
axis its static map (command against reading, up and down the range, the fitted
line) and its step response (the commanded trajectory, the readings, the fitted
lag with dead time), both on the reading's own scale.
"""

import html

import numpy as np
from matplotlib.figure import Figure

from borfeo_ros.analysis.reports.report_figures import data_uri, figure_png
from borfeo_ros.files import write_shared_file
from borfeo_ros.robot.commissioning import describe_flag

CSS = """
body { font-family: sans-serif; max-width: 1100px; margin: 1em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.1em; border-bottom: 1px solid #ccc; margin-top: 1.4em; }
table { border-collapse: collapse; font-size: 0.85em; }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f2f2f2; } td.text { text-align: left; }
tr.faulty td { background: #fff3e0; }
img { max-width: 100%; }
.note { color: #555; font-size: 0.9em; }
"""

UP, DOWN, FIT, MEASURED = "#1f77b4", "#d62728", "#444444", "#2ca02c"


def _figure(v, fmt):
    return "\u2013" if v is None else fmt % v


def axis_png(a):
    """PNG bytes of one axis: its static map and its step response, side by side."""
    fig = Figure(figsize=(9.0, 3.0))
    static, step = fig.subplots(1, 2)
    sm = a.static_map
    if sm is not None:
        for readings, colour, marker, label in ((sm.up, UP, "^", "going up"), (sm.down, DOWN, "v", "coming down")):
            pts = [(v, r) for v, r in zip(sm.levels, readings) if r is not None]
            if pts:
                static.plot(*zip(*pts), marker, color=colour, ms=7, alpha=0.8, label=label)
        x = np.array([min(sm.levels), max(sm.levels)], dtype=float)
        static.plot(x, a.reading_offset + a.reading_gain * x, "-", color=FIT, lw=1,
                    label="fit: %.1f %+.3f \u00d7 command" % (a.reading_offset, a.reading_gain))
    static.set_xlabel("command")
    static.set_ylabel("reading")
    static.set_ylim(-8, 263)        # the sensor's whole range: a dead axis shows flat, not as noise
    static.set_title("static map", fontsize=10)
    static.legend(fontsize=7, loc="best")
    if a.step is not None:
        st = a.step
        t = np.asarray(st.t)
        # The steps as sent, held until the next, drawn on the reading's scale through the static map.
        times = np.concatenate([[t[0]], st.command_t, [t[-1]]])
        values = a.reading_offset + a.reading_gain * np.concatenate([[st.before], st.command_v, st.command_v[-1:]])
        step.step(times, values, where="post", color=UP, lw=1, label="commanded (as a reading)")
        step.plot(t, st.measured, ".", color=MEASURED, ms=4, label="measured")
        step.plot(t, st.model, "-", color=FIT, lw=1,
                  label="model: tau %.3f s, dead time %.3f s" % (a.tau, a.dead_time))
        step.legend(fontsize=7, loc="best")
    else:
        step.text(0.5, 0.5, "no step response fitted\n(the reading did not follow)", ha="center", va="center",
                  transform=step.transAxes, fontsize=9)
    step.set_xlabel("s from the step's first command")
    step.set_ylabel("reading")
    step.set_title("step response", fontsize=10)
    fig.suptitle("x%d %s%s" % (a.axis, a.name, "  [%s]" % ", ".join(a.flags) if a.flags else ""), fontsize=11)
    fig.tight_layout()
    return figure_png(fig, dpi=80)


def _e(x):
    return html.escape(str(x))


def _table(c, robot):
    header = ["axis", "name", "gain", "offset", "tau (s)", "dead time (s)", "deadband", "hysteresis", "noise",
              "reached"] + (["tolerance"] if robot is not None else []) + ["flags"]
    rows = ["<tr>%s</tr>" % "".join("<th>%s</th>" % _e(h) for h in header)]
    for i, a in sorted(c.axes.items()):
        cells = ["x%d" % i, ("text", a.name), "%.3f" % a.reading_gain, "%.1f" % a.reading_offset,
                 _figure(a.tau, "%.3f"), _figure(a.dead_time, "%.3f"), "%.1f" % a.deadband, "%.1f" % a.hysteresis,
                 "%.2f" % a.noise, str(a.reached)]
        if robot is not None:
            cells.append(str(c.tolerance(i, robot.arrival_tolerance[i])))
        cells.append(("text", ", ".join(a.flags) or "\u2013"))
        rows.append("<tr%s>%s</tr>" % (" class=\"faulty\"" if a.flags else "", "".join(
            "<td class=\"text\">%s</td>" % _e(v[1]) if isinstance(v, tuple) else "<td>%s</td>" % _e(v)
            for v in cells)))
    return "<table>\n%s\n</table>" % "\n".join(rows)


def report_html(c, robot=None):
    """The page for a Commissioning (`robot`, when given, adds each axis's arrival tolerance)."""
    faulty = c.faulty()
    words = "".join("<li>x%d %s: %s</li>" % (i, _e(c.axes[i].name), _e("; ".join(describe_flag(f) for f in flags)))
                    for i, flags in faulty.items()) or "<li>none</li>"
    figures = "\n".join("<h2>x%d %s</h2>\n<img alt=\"x%d static map and step response\" src=\"%s\">"
                        % (i, _e(a.name), i, data_uri(axis_png(a))) for i, a in sorted(c.axes.items()))
    body = """<h1>Commissioning of %s</h1>
<p class="note">%s UTC. %s<br>Robot file sha256 %s. Readings: reading = offset + gain &times; command (raw
units); deadband, hysteresis and noise in command units; the bridge's settle time is the slowest axis's dead
time + 3 tau: %.2f s.</p>
<h2>Faulty axes</h2>
<ul>%s</ul>
<h2>Figures</h2>
%s
%s""" % (_e(c.robot), _e(c.date), _e(c.source), _e(c.robot_sha256), c.settle_time(), words, _table(c, robot),
         figures)
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>Commissioning of %s"
            "</title>\n<style>%s</style>\n</head>\n<body>\n%s\n</body>\n</html>\n" % (_e(c.robot), CSS, body))


def write_report(path, c, robot=None):
    """The commissioning's HTML page (static map, step responses) written to `path`; returns it."""
    text = report_html(c, robot)
    write_shared_file(path, lambda f: f.write(text))
    return path
