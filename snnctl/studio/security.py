"""What keeps other web pages, other local servers and other machines from driving the studio.

Three checks run on every request, before the app sees it (a pure ASGI middleware, :class:`Guard`):

1. **Host allow-list.** The ``Host`` header must name this machine (``127.0.0.1``, ``localhost``, ``[::1]``,
   or the address the studio was told to bind). A page on another site that re-points its own name at
   127.0.0.1 (DNS rebinding) sends its own name as ``Host`` and is refused with 403.
2. **Same origin for changes.** A request that changes state (any method but GET, HEAD, OPTIONS) is refused
   with 403 when the browser says it comes from another site: ``Sec-Fetch-Site`` other than ``same-origin``
   or ``none``, or an ``Origin`` whose host and port are not the request's own. This stops the cross-site
   ``text/plain`` POST that a browser sends without a CORS preflight (and is the only such check when the
   token is switched off).
3. **A per-launch token, in a header only.** ``snnctl studio`` makes a random token at start-up and prints
   the address with the token in its *fragment* (``http://127.0.0.1:PORT/#token=…``), which a browser never
   sends to any server. The page moves it into ``sessionStorage`` (kept per origin, so per port, and per
   tab), drops it from the address bar, and sends it in the ``X-Snnctl-Token`` header on every API call
   (``Authorization: token …`` is accepted too, for scripts). Without it: 403 with a message saying to open
   the printed address.

   Nothing else carries the token. No cookie: browsers do not keep cookies apart by port, so a cookie of
   the studio's would be sent to every other server on 127.0.0.1 the browser visits, which could replay it.
   No ``?token=`` query parameter either: a URL's query is sent to the server and lands in access logs, the
   browser's history and ``Referer`` headers, and the page has no use for it; such a request is refused with
   a message saying to send the header. A cross-site page cannot send the header at all (a custom header
   needs a CORS preflight, which the studio never grants).

The page shell (``/``, static HTML without data), the studio's own script and style files and the three.js
files are served without the token: they are the package's public code. Every response carries
:data:`SECURITY_HEADERS` (no ``Referer`` is sent from the page, no framing by other sites, no MIME sniffing,
API answers not cached). ``docs/studio.md`` (*Protection*) has the threat model.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import re
import secrets
from collections.abc import Iterable, MutableMapping
from typing import Any
from urllib.parse import parse_qs, urlsplit

from starlette.responses import JSONResponse

__all__ = ["Guard", "BodyLimit", "new_token", "LOOPBACK_HOSTS", "TOKEN_HEADER", "is_loopback", "page_policy",
           "SECURITY_HEADERS"]

LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
TOKEN_HEADER = "x-snnctl-token"
SECURITY_HEADERS: tuple[tuple[bytes, bytes], ...] = (
    (b"referrer-policy", b"no-referrer"),
    (b"x-content-type-options", b"nosniff"),
    (b"x-frame-options", b"DENY"),
    (b"cross-origin-resource-policy", b"same-origin"),
    (b"cross-origin-opener-policy", b"same-origin"),
)
"""Headers added to every response (``Cache-Control: no-store`` is added to the API's too)."""
_SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
_PUBLIC_PREFIXES = ("/static/", "/vendor/")
_PUBLIC_PATHS = frozenset({"/", "/favicon.ico"})
_INLINE_SCRIPT = re.compile(r"<script\b[^>]*>(.*?)</script>", re.S | re.I)
_NEEDS_TOKEN = ("refused: this studio needs its token; open the address snnctl studio printed "
                "(http://…/#token=…), or send the token in the X-Snnctl-Token header")


def new_token() -> str:
    """A random token for one launch of the studio (32 URL-safe characters).

    >>> len(new_token()), new_token() != new_token()
    (32, True)
    """
    return secrets.token_urlsafe(24)


def is_loopback(host: str) -> bool:
    """True for an address or name of this machine only.

    >>> is_loopback("127.0.0.1"), is_loopback("0.0.0.0"), is_loopback("localhost")
    (True, False, True)
    """
    h = host.strip("[]").lower()
    return h in LOOPBACK_HOSTS or h.startswith("127.")


def page_policy(html: str) -> str:
    """The ``Content-Security-Policy`` of the page ``html``: its own files only, its inline scripts by hash.

    The page's one inline script is the import map; it is allowed by its SHA-256, so no other inline script
    (an injected one) runs. Nothing is loaded from elsewhere, and no other site may frame the page.

    >>> "script-src 'self' 'sha256-" in page_policy('<script type="importmap">{}</script>')
    True
    """
    hashes = " ".join("'sha256-" + base64.b64encode(hashlib.sha256(m.encode("utf-8")).digest()).decode() + "'"
                      for m in _INLINE_SCRIPT.findall(html) if m.strip())
    return ("default-src 'none'; script-src 'self' " + hashes + "; style-src 'self'; img-src 'self' blob: data:; "
            "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'")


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
    """The ASGI middleware of the three checks above; it also adds :data:`SECURITY_HEADERS` to every answer.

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

    def _token_ok(self, headers: dict) -> bool:
        if self.token is None:
            return True
        given = []
        if TOKEN_HEADER in headers:
            given.append(headers[TOKEN_HEADER])
        auth = headers.get("authorization", "")
        if auth.lower().startswith("token "):
            given.append(auth[6:].strip())
        return any(hmac.compare_digest(g.encode("utf-8", "replace"), self.token.encode()) for g in given)

    def _refusal(self, scope: dict, headers: dict) -> JSONResponse | None:
        """The 403 for a request one of the checks refuses, or None."""
        host, port = _split_host(headers.get("host", ""))
        if self.allowed_hosts is not None and host not in self.allowed_hosts:
            return _deny(403, f"refused: Host {host!r} is not this studio's address (allowed: "
                              f"{', '.join(sorted(self.allowed_hosts))}); open the address snnctl studio printed")
        method = scope.get("method", "GET").upper()
        if method not in _SAFE_METHODS:
            site = headers.get("sec-fetch-site")
            if site is not None and site not in ("same-origin", "none"):
                return _deny(403, f"refused: a {site} request may not change the studio's state")
            origin = headers.get("origin")
            if origin is not None:
                try:
                    o = urlsplit(origin)
                    o_host = (o.hostname or "").lower()
                    o_port = str(o.port) if o.port else {"http": "80", "https": "443"}.get(o.scheme)
                except ValueError:  # a malformed Origin (bad IPv6 brackets, port out of range): not this studio's
                    o_host, o_port = "", None
                if origin == "null" or o_host != host or o_port != (port or "80"):
                    return _deny(403, f"refused: Origin {origin!r} is not this studio's address")
        path = scope.get("path", "")
        if path.startswith(_PUBLIC_PREFIXES) or path in _PUBLIC_PATHS or self._token_ok(headers):
            return None
        if "token" in parse_qs(scope.get("query_string", b"").decode("latin-1")):
            return _deny(403, "refused: the studio does not take its token in the URL (?token=…: URLs end up in "
                              "logs, history and Referer headers); send it in the X-Snnctl-Token header, or open "
                              "the address snnctl studio printed (http://…/#token=…)")
        return _deny(403, _NEEDS_TOKEN)

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        is_api = scope.get("path", "").startswith("/api/")

        async def send_with_headers(message: MutableMapping[str, Any]) -> None:
            if message["type"] == "http.response.start":
                extra = SECURITY_HEADERS + (((b"cache-control", b"no-store"),) if is_api else ())
                message = {**message, "headers": [*message.get("headers", ()), *extra]}
            await send(message)

        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", ())}
        refusal = self._refusal(scope, headers)
        if refusal is not None:
            return await refusal(scope, receive, send_with_headers)
        return await self.app(scope, receive, send_with_headers)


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
