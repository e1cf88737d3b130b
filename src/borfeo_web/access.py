"""Who may use a borfeo web server: a bind address and, beyond loopback, a token.

ROS 1 has no authentication: whoever reaches a console page could cancel a run
or move the face through it. So a server binds to 127.0.0.1 unless told
otherwise, and a bind that other machines can reach (a LAN address, 0.0.0.0)
needs an access token. The token is generated when none is given, printed at
start as part of the URL to open (`?token=...`), and then kept by the browser
in a cookie so that the pages' own requests carry it. A request without it
gets 401, one with a wrong token 403, each with a message saying what to do.

A lab's tablets keep one URL: the token can be kept in a file (`token
"saved"`, the launch files' default: <runs_root>/web_token, made the first
time, readable by its owner only), and the printed URL names an address
other machines can open (ROS_IP, ROS_HOSTNAME, or this machine's own).

This is a shared secret on plain HTTP, enough to keep a lab's other devices
and curious passers-by on the same network away; it is not protection against
someone who can read the traffic.
"""

from __future__ import annotations

import hmac
import ipaddress
import os
import secrets
import socket
from dataclasses import dataclass
from typing import Optional
from urllib.parse import quote

from aiohttp import web

TOKEN_PARAM = "token"
COOKIE_NAME = "borfeo_token"
MIN_TOKEN_LENGTH = 8
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
# The token settings that are not a token: kept in a file, or a new one every start.
TOKEN_SAVED = "saved"
TOKEN_NEW = "new"
TOKEN_FILE = "web_token"
WILDCARDS = ("0.0.0.0", "::", "")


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
    # The address put in printed URLs for a wildcard bind (reachable_address); None: unknown.
    public_host: Optional[str] = None
    # Where the token is kept (token "saved"), None for a token given or made for this start.
    token_file: Optional[str] = None

    @property
    def needs_token(self) -> bool:
        return self.token is not None

    @property
    def reachable(self) -> bool:
        """Whether other machines (a tablet) can open the URLs."""
        return not is_loopback(self.host)

    def url(self, port: Optional[int] = None, path: str = "/") -> str:
        """The URL to print at start; with the token when one is needed.

        `port` overrides the configured one (a server bound to port 0 knows
        its real port only once started)."""
        shown = self.host
        if shown in WILDCARDS:
            shown = self.public_host or "<this machine's address>"
        if ":" in shown:
            shown = "[%s]" % shown
        url = "http://%s:%d%s" % (shown, self.port if port is None else port, path)
        if self.token is not None:
            url += "?%s=%s" % (TOKEN_PARAM, quote(self.token, safe=""))
        return url

    def links(self, port: Optional[int] = None) -> dict:
        """What the console shows of itself: its URL, the raters' pages' (the tablet's QR
        code: `rate`, or `compare` for a run that asks people to compare two faces) and
        whether other machines can open them."""
        return {"console": self.url(port), "rate": self.url(port, "/rate"), "compare": self.url(port, "/compare"),
                "reachable": self.reachable}


def resolve_access(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                   token: Optional[str] = None, token_file: Optional[str] = None,
                   public_host: Optional[str] = None) -> Access:
    """Check a bind configuration; give a LAN bind without a token one.

    `token`: a token; "" / None / "new": a LAN bind gets a new one; "saved":
    a LAN bind takes the one kept in `token_file` (made there the first
    time). On loopback a given token is still enforced (a lab may want one on
    a shared machine); "saved" and "new" give it none. Raises ValueError
    naming the setting that is wrong."""
    if not isinstance(host, str) or not host.strip():
        raise ValueError("host must be an address to bind, e.g. 127.0.0.1 (this machine only) "
                         "or 0.0.0.0 (every interface, needs a token); got %r" % (host,))
    host = host.strip()
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError("port must be an integer in 0..65535 (0: any free port); got %r" % (port,))
    if token is not None and not isinstance(token, str):
        raise ValueError("token must be a string; got %r" % (token,))
    kept_in = None
    if token == TOKEN_SAVED:
        if not token_file:
            raise ValueError("token %r needs a file to keep it in" % TOKEN_SAVED)
        token, kept_in = (None, None) if is_loopback(host) else (saved_token(token_file), token_file)
    elif token in ("", TOKEN_NEW):
        token = None
    elif token is not None and len(token) < MIN_TOKEN_LENGTH:
        raise ValueError("token must have at least %d characters, or be %s (kept in a file) or %s "
                         "(a new one every start)" % (MIN_TOKEN_LENGTH, TOKEN_SAVED, TOKEN_NEW))
    if token is None and not is_loopback(host):
        token = secrets.token_urlsafe(16)
    return Access(host=host, port=port, token=token, public_host=public_host, token_file=kept_in)


def saved_token(path: str) -> str:
    """The token kept in `path`; the first time a new one, written there readable by its
    owner only. Raises ValueError naming the file when it cannot be read or written."""
    try:
        with open(path, encoding="utf-8") as f:
            token = f.read().strip()
    except FileNotFoundError:
        token = secrets.token_urlsafe(16)
        try:
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            return saved_token(path)  # another node made it just now
        except OSError as e:
            raise ValueError("cannot keep the access token in %s: %s" % (path, e.strerror)) from None
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(token + "\n")
        return token
    except OSError as e:
        raise ValueError("cannot read the access token from %s: %s" % (path, e.strerror)) from None
    if len(token) < MIN_TOKEN_LENGTH:
        raise ValueError("%s holds a token of %d characters; a token needs %d or more (delete the file "
                         "to have a new one made)" % (path, len(token), MIN_TOKEN_LENGTH))
    return token


def reachable_address(bind_host: str, env=None, interfaces=None) -> Optional[str]:
    """The address other machines open for a server bound to `bind_host`: the bind address
    itself, or for a wildcard bind ROS_IP, ROS_HOSTNAME (as ROS 1 is told to advertise
    this machine), else this machine's first non-loopback interface address; None when
    there is none. `env` and `interfaces` replace os.environ and interface_addresses()."""
    if bind_host not in WILDCARDS:
        return bind_host
    env = os.environ if env is None else env
    for name in ("ROS_IP", "ROS_HOSTNAME"):
        value = (env.get(name) or "").strip()
        if value and not is_loopback(value):
            return value
    found = [a for a in (interface_addresses() if interfaces is None else interfaces) if not is_loopback(a)]
    return found[0] if found else None


def interface_addresses():
    """This machine's IPv4 interface addresses (Linux's SIOCGIFADDR; [] where it has none).
    Read from the kernel: nothing is sent."""
    try:
        import fcntl
        import struct
        names = [name for _, name in socket.if_nameindex()]
    except (ImportError, OSError):
        return []
    found = []
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for name in names:
            try:
                packed = fcntl.ioctl(s.fileno(), 0x8915, struct.pack("256s", name[:15].encode()))  # SIOCGIFADDR
            except OSError:
                continue  # no IPv4 address
            found.append(socket.inet_ntoa(packed[20:24]))
    return found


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
