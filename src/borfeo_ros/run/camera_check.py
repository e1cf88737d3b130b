"""The camera's own look at a trial: did the face move at all?

The bridge's checks all rest on the controller's readings. The scorer, with the
face box locked at neutral, says how far each scored crop is from the neutral
one (1 - correlation, scoring/face_lock.py); a large move that leaves it as at
neutral was not seen by the camera, whatever the readings say.
"""

# A move of at least this many units in all (L1, from neutral) must change the locked
# crop by more than UNCHANGED (1 - correlation) or the camera did not see it happen (a
# frozen face under readings that say it moved). Measured on the simulated face: neutral
# frames repeat within 5e-5; the least visible single actuator at its search bound
# (x6, lower lids at 140) changes the crop by 0.0026, a random pose by 0.013-0.13.
CAMERA_CHECK_MOVE = 255
UNCHANGED = 0.001


def camera_saw_move(values, neutral, change):
    """False when a move far enough from neutral left the locked crop as at neutral;
    True otherwise (also when nothing was locked: `change` None or < 0)."""
    if change is None or change < 0:
        return True
    moved = sum(abs(int(v) - int(n)) for v, n in zip(values, neutral))
    return moved < CAMERA_CHECK_MOVE or change > UNCHANGED
