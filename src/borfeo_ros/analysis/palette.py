"""One colour per emotion (in EMOTIONS order), the same in a run's report and a rating study's plots."""

EMOTION_COLORS = ("#d62728", "#8c564b", "#9467bd", "#ff7f0e", "#1f77b4", "#2ca02c", "#7f7f7f")
