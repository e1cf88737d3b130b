"""People's pairwise choices as the console reads them: borfeo/comparison_request and the service's names.

optimizer_node (objective preference) latches `borfeo/comparison_request`
(ComparisonRequest) whenever the pair that awaits answers changes, and
offers `borfeo/submit_comparison` (SubmitComparison). The web node turns the
message into the snapshot its state keeps (`ConsoleState.set_comparison`).
"""

SUBMIT = "borfeo/submit_comparison"
REQUEST = "borfeo/comparison_request"


def snapshot_from_msg(msg):
    """A ComparisonRequest as the console's comparison snapshot (the pair's fields only while
    it awaits answers; timeout_s None: it waits as long as it takes)."""
    snapshot = {"awaiting": bool(msg.awaiting),
                "last_trial": None if msg.last_trial < 0 else int(msg.last_trial),
                "last_outcome": msg.last_outcome or None}
    if msg.awaiting:
        snapshot.update(trial=int(msg.trial), other=int(msg.other), emotion=msg.emotion,
                        trial_image=msg.trial_image or None, other_image=msg.other_image or None,
                        min_raters=int(msg.min_raters), raters=list(msg.raters),
                        waiting_s=float(msg.waiting_seconds), timeout_s=float(msg.timeout_seconds) or None)
    return snapshot
