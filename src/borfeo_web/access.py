"""Who may use a borfeo web server: a bind address and, beyond loopback, a token.

ROS 1 has no authentication: whoever reaches a console page could cancel a run
or move the face through it. So a server binds to 127.0.0.1 unless told
otherwise, and a bind that other machines can reach (a LAN address, 0.0.0.0)
needs an access token. The token is generated when none is given, printed at
start as part of the URL to open (`?token=...`), and then kept by the browser
in a cookie so that the pages' own requests carry it. A request without it
gets 401, one with a wrong token 403, each with a message saying what to do.

This is a shared secret on plain HTTP, enough to keep a lab's other devices
and curious passers-by on the same network away; it is not protection against
someone who can read the traffic.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from dataclasses import dataclass
from typing import Optional
from urllib.parse import quote

from aiohttp import web

TOKEN_PARAM = "token"
COOKIE_NAME = "borfeo_token"
MIN_TOKEN_LENGTH = 8
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


def is_loopback(host: str) -> bool:
    """True for addresses only this machine can reach (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: it may resolve to anything


@dataclass(frozen=True)
class Access:
    """A validated bind address, port and (for a non-loopback bind) token."""

    host: str
    port: int
    token: Optional[str]

    @property
    def needs_token(self) -> bool:
        return self.token is not None

    def url(self, port: Optional[int] = None, path: str = "/") -> str:
        """The URL to print at start; with the token when one is needed.

        `port` overrides the configured one (a server bound to port 0 knows
        its real port only once started)."""
        shown = self.host
        if shown in ("0.0.0.0", "::", ""):
            shown = "<this machine's address>"
        elif ":" in shown:
            shown = "[%s]" % shown
        url = "http://%s:%d%s" % (shown, self.port if port is None else port, path)
        if self.token is not None:
            url += "?%s=%s" % (TOKEN_PARAM, quote(self.token, safe=""))
        return url


def resolve_access(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                   token: Optional[str] = None) -> Access:
    """Check a bind configuration; generate a token if a LAN bind has none.

    On loopback a given token is still enforced (a lab may want one on a
    shared machine); an empty token means none. Raises ValueError naming the
    setting that is wrong."""
    if not isinstance(host, str) or not host.strip():
        raise ValueError("host must be an address to bind, e.g. 127.0.0.1 (this machine only) "
                         "or 0.0.0.0 (every interface, needs a token); got %r" % (host,))
    host = host.strip()
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError("port must be an integer in 0..65535 (0: any free port); got %r" % (port,))
    if token is not None and not isinstance(token, str):
        raise ValueError("token must be a string; got %r" % (token,))
    if token == "":
        token = None
    if token is not None and len(token) < MIN_TOKEN_LENGTH:
        raise ValueError("token must have at least %d characters (leave it empty to have one "
                         "generated)" % MIN_TOKEN_LENGTH)
    if token is None and not is_loopback(host):
        token = secrets.token_urlsafe(16)
    return Access(host=host, port=port, token=token)


def _presented_token(request: web.Request):
    """(token, source) from the query, an Authorization header or the cookie."""
    if TOKEN_PARAM in request.query:
        return request.query[TOKEN_PARAM], "query"
    auth = request.headers.get("Authorization", "")
    if auth.startswith("Bearer "):
        return auth[len("Bearer "):].strip(), "header"
    if COOKIE_NAME in request.cookies:
        return request.cookies[COOKIE_NAME], "cookie"
    return None, None


def _refusal(request: web.Request, status: int, message: str) -> web.Response:
    if request.path.startswith("/api/") or "application/json" in request.headers.get("Accept", ""):
        return web.json_response({"error": message}, status=status)
    return web.Response(status=status, text=message + "\n", content_type="text/plain")


def access_middleware(access: Access):
    """An aiohttp middleware that enforces `access.token` (a no-op without one)."""

    @web.middleware
    async def check_token(request: web.Request, handler):
        if access.token is None:
            return await handler(request)
        presented, source = _presented_token(request)
        if presented is None:
            return _refusal(request, 401, "this borfeo server needs its access token: open the URL "
                            "printed when it started (it ends in ?%s=...)" % TOKEN_PARAM)
        if not hmac.compare_digest(presented.encode("utf-8"), access.token.encode("utf-8")):
            where = {"query": "the ?%s= parameter" % TOKEN_PARAM, "header": "the Authorization header",
                     "cookie": "the cookie kept from an earlier visit"}[source]
            return _refusal(request, 403, "wrong access token in %s: use the URL printed when this "
                            "server started" % where)
        response = await handler(request)
        # A streaming response (server-sent events) has sent its headers already.
        if (source == "query" and not response.prepared
                and request.cookies.get(COOKIE_NAME) != access.token):
            response.set_cookie(COOKIE_NAME, access.token, httponly=True, samesite="Strict", path="/")
        return response

    return check_token
