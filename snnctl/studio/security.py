"""What keeps other web pages and other machines from driving the studio (as Jupyter's server does).

Three checks run on every request, before the app sees it (a pure ASGI middleware, :class:`Guard`):

1. **Host allow-list.** The ``Host`` header must name this machine (``127.0.0.1``, ``localhost``, ``[::1]``,
   or the address the studio was told to bind). A page on another site that re-points its own name at
   127.0.0.1 (DNS rebinding) sends its own name as ``Host`` and is refused with 403.
2. **Same origin for changes.** A request that changes state (any method but GET, HEAD, OPTIONS) is refused
   with 403 when the browser says it comes from another site: ``Sec-Fetch-Site`` other than ``same-origin``
   or ``none``, or an ``Origin`` whose host and port are not the request's own. This stops the cross-site
   ``text/plain`` POST that a browser sends without a CORS preflight.
3. **A per-launch token.** ``snnctl studio`` makes a random token at start-up and prints the address with
   ``?token=…``. Every ``/api/`` request must carry it, in the ``X-Snnctl-Token`` header, as
   ``Authorization: token …``, or in the ``snnctl_studio_token_PORT`` cookie that the page sets when it is
   opened from the printed address (one per port: cookies do not tell ports apart, and two studios may run)
   (``HttpOnly``, ``SameSite=Strict``, so other sites' requests do not carry it).
   Without it: 403 with a message saying to open the printed address.

The studio's own static files and the three.js files are served without the token (they are the package's
public code); the page itself and the API are not.
"""

from __future__ import annotations

import hmac
import secrets
from http.cookies import SimpleCookie
from typing import Any, Iterable
from urllib.parse import parse_qs, urlsplit

from starlette.responses import JSONResponse

__all__ = ["Guard", "BodyLimit", "new_token", "LOOPBACK_HOSTS", "TOKEN_COOKIE", "TOKEN_HEADER", "is_loopback",
           "token_cookie"]

LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
TOKEN_COOKIE = "snnctl_studio_token"
"""Prefix of the token cookie's name; :func:`token_cookie` adds the port."""
TOKEN_HEADER = "x-snnctl-token"
_SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
_PUBLIC_PREFIXES = ("/static/", "/vendor/")
_PUBLIC_PATHS = frozenset({"/favicon.ico"})


def new_token() -> str:
    """A random token for one launch of the studio (32 URL-safe characters).

    >>> len(new_token()), new_token() != new_token()
    (32, True)
    """
    return secrets.token_urlsafe(24)


def token_cookie(host_header: str) -> str:
    """The token cookie's name for the studio reached as ``host_header``.

    >>> token_cookie("127.0.0.1:8765"), token_cookie("localhost")
    ('snnctl_studio_token_8765', 'snnctl_studio_token_80')
    """
    return f"{TOKEN_COOKIE}_{_split_host(host_header)[1] or '80'}"


def is_loopback(host: str) -> bool:
    """True for an address or name of this machine only.

    >>> is_loopback("127.0.0.1"), is_loopback("0.0.0.0"), is_loopback("localhost")
    (True, False, True)
    """
    h = host.strip("[]").lower()
    return h in LOOPBACK_HOSTS or h.startswith("127.")


def _split_host(value: str) -> tuple[str, str | None]:
    """``("example.org", "8765")`` from a Host header value (IPv6 in brackets kept whole)."""
    value = value.strip().lower()
    if value.startswith("["):
        end = value.find("]")
        host, rest = value[1:end], value[end + 1:]
        return host, rest[1:] if rest.startswith(":") else None
    host, _, port = value.partition(":")
    return host, port or None


def _deny(status: int, detail: str) -> JSONResponse:
    return JSONResponse(status_code=status, content={"detail": detail})


class Guard:
    """The ASGI middleware of the three checks above.

    Parameters
    ----------
    app : ASGI app
    token : str or None
        The launch token; ``None`` switches the token check off (only for a studio bound to loopback).
    allowed_hosts : iterable of str, or None
        Host names accepted in the ``Host`` header; ``None`` accepts any (a studio bound to every interface,
        where the token is required).
    """

    def __init__(self, app: Any, *, token: str | None, allowed_hosts: Iterable[str] | None):
        self.app = app
        self.token = token
        self.allowed_hosts = None if allowed_hosts is None else frozenset(h.strip("[]").lower() for h in allowed_hosts)

    def _token_ok(self, headers: dict, query: bytes, cookie_name: str) -> bool:
        if self.token is None:
            return True
        given = []
        if TOKEN_HEADER in headers:
            given.append(headers[TOKEN_HEADER])
        auth = headers.get("authorization", "")
        if auth.lower().startswith("token "):
            given.append(auth[6:].strip())
        if "cookie" in headers:
            c = SimpleCookie()
            try:
                c.load(headers["cookie"])
            except Exception:  # a malformed cookie header carries no token
                c = SimpleCookie()
            if cookie_name in c:
                given.append(c[cookie_name].value)
        given += parse_qs(query.decode("latin-1")).get("token", [])
        return any(hmac.compare_digest(g.encode("utf-8", "replace"), self.token.encode()) for g in given)

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", ())}
        host, port = _split_host(headers.get("host", ""))
        if self.allowed_hosts is not None and host not in self.allowed_hosts:
            return await _deny(403, f"refused: Host {host!r} is not this studio's address (allowed: "
                                    f"{', '.join(sorted(self.allowed_hosts))}); open the address snnctl studio "
                                    "printed")(scope, receive, send)
        method = scope.get("method", "GET").upper()
        if method not in _SAFE_METHODS:
            site = headers.get("sec-fetch-site")
            if site is not None and site not in ("same-origin", "none"):
                return await _deny(403, f"refused: a {site} request may not change the studio's state")(
                    scope, receive, send)
            origin = headers.get("origin")
            if origin is not None:
                o = urlsplit(origin)
                o_host = (o.hostname or "").lower()
                o_port = str(o.port) if o.port else {"http": "80", "https": "443"}.get(o.scheme)
                r_port = port or "80"
                if origin == "null" or o_host != host or o_port != r_port:
                    return await _deny(403, f"refused: Origin {origin!r} is not this studio's address")(
                        scope, receive, send)
        path = scope.get("path", "")
        if path.startswith(_PUBLIC_PREFIXES) or path in _PUBLIC_PATHS:
            return await self.app(scope, receive, send)
        if not self._token_ok(headers, scope.get("query_string", b""), token_cookie(headers.get("host", ""))):
            return await _deny(403, "refused: this studio needs its token; open the address snnctl studio printed "
                                    "(http://…/?token=…), or send the token in the X-Snnctl-Token header")(
                scope, receive, send)
        return await self.app(scope, receive, send)


class BodyLimit:
    """Refuse request bodies over ``limit`` bytes with 413 before they are read into memory (pure ASGI)."""

    def __init__(self, app: Any, limit: int):
        self.app = app
        self.limit = limit

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        too_big = _deny(413, f"request body too large: the limit is {self.limit} bytes")
        for k, v in scope.get("headers", ()):
            if k == b"content-length":
                if not v.isdigit() or len(v) > 18:
                    return await _deny(400, "malformed Content-Length header")(scope, receive, send)
                if int(v) > self.limit:
                    return await too_big(scope, receive, send)
        # read the whole body first (it is at most `limit` bytes), so an over-long chunked body is refused
        # with 413 before the app sees any of it
        chunks, seen = [], 0
        while True:
            msg = await receive()
            if msg["type"] != "http.request":
                return  # the client went away
            chunks.append(msg.get("body", b""))
            seen += len(chunks[-1])
            if seen > self.limit:
                return await too_big(scope, receive, send)
            if not msg.get("more_body", False):
                break
        body = b"".join(chunks)
        sent = False

        async def replay():
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)
