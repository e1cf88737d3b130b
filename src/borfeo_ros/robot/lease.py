"""One owner of the face at a time: a lease with a time to live.

A run takes the face, renews the lease while it lives, and releases it when
it ends; a run that dies simply stops renewing and the lease expires. While
the lease is held, moves from anyone else are refused. The operator's
emergency neutral revokes it whatever happens, and a revoked token stays
refused: the run that held it cannot go on as if nothing had happened.
"""

import uuid


class FaceLease:
    """The face's lease: who holds it, until when, and the tokens the operator took back."""

    def __init__(self, default_ttl=5.0):
        self.default_ttl = float(default_ttl)
        self.token = None
        self.holder = ""
        self.expires = 0.0
        self.revoked = set()

    def held(self, now):
        """Whether someone holds the lease at `now` (an expired one is dropped)."""
        if self.token is not None and now >= self.expires:
            self.token, self.holder = None, ""
        return self.token is not None

    def take(self, holder, ttl, now):
        """(ok, message, token): a fresh lease, or who has the face."""
        if self.held(now):
            return False, self.busy_message(now), ""
        self.token, self.holder = uuid.uuid4().hex, str(holder) or "?"
        self.expires = now + (float(ttl) if ttl and ttl > 0 else self.default_ttl)
        return True, "the face is yours (%s)" % self.holder, self.token

    def renew(self, token, ttl, now):
        """(ok, message): the holder's lease extended by `ttl` (or the default), or why not."""
        if token in self.revoked:
            return False, "the lease was taken back by the operator (emergency neutral)"
        if not self.held(now) or token != self.token:
            return False, "the lease is gone (expired or taken back by the operator)"
        self.expires = now + (float(ttl) if ttl and ttl > 0 else self.default_ttl)
        return True, "renewed"

    def release(self, token, now):
        """(ok, message): the lease given up, when `token` holds it."""
        if self.held(now) and token == self.token:
            self.token, self.holder = None, ""
            return True, "released"
        return False, "not the holder of the face"

    def revoke(self):
        """Take the lease back (emergency neutral); its token stays refused. Returns who held it."""
        if self.token is not None:
            self.revoked.add(self.token)
        holder, self.token, self.holder = self.holder, None, ""
        return holder

    def allows(self, token, now):
        """Whether a move with `token` may go: nobody holds the face, or `token` does."""
        if token and token in self.revoked:
            return False
        return not self.held(now) or token == self.token

    def refusal(self, token, now):
        """Why `allows(token, now)` said no."""
        if token and token in self.revoked:
            return "its lease was taken back by the operator (emergency neutral); a new run takes the face anew"
        return self.busy_message(now)

    def busy_message(self, now):
        """Who holds the face, for how long, and how to take it back."""
        return "the face is in use by %s (lease for %.1f s more, renewed while it runs); " \
               "rosservice call /borfeo/emergency_neutral takes it back" % (self.holder, self.expires - now)
