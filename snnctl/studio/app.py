"""The studio's web app factory: a FastAPI application over one loaded motion (§4.5, Figs. 10–11).

:func:`create_app` makes a :class:`~snnctl.studio.state.StudioState` (the shared
state and everything that changes it), wires the routers of
:mod:`snnctl.studio.routes` to it, maps the package's errors to HTTP statuses,
and wraps the app in the guards of :mod:`snnctl.studio.security` (Host
allow-list, same-origin check for changes, launch token in a header) and a body limit
(:data:`~snnctl.studio.models.MAX_BODY_BYTES`, 413 before the body is read).
At start-up (the app's lifespan) the engine is warmed up in the background, so
the first retrain meets the same time budget as the second.

Only the app's own static files (a fixed list, made at start-up), the
three.js files it needs (a fixed list) and the loaded motion (through the API)
are served; no request names a file path.
"""


from __future__ import annotations

import asyncio
import contextlib
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException

from snnctl.errors import InputFileNotFoundError, SnnctlError, UnknownDOFError, WordSyntaxError
from snnctl.studio import _motion
from snnctl.studio.assets import VENDOR_FILES, find_node_modules
from snnctl.studio.models import MAX_BODY_BYTES
from snnctl.studio.routes import MEDIA, api_router, pages_router
from snnctl.studio.security import LOOPBACK_HOSTS, BodyLimit, Guard, new_token
from snnctl.studio.state import StudioBusy, StudioConflict, StudioState

__all__ = ["create_app", "find_node_modules", "VENDOR_FILES", "STATIC_DIR"]

STATIC_DIR = Path(__file__).with_name("static")


def _error(status: int, detail: str, **extra: Any) -> JSONResponse:
    return JSONResponse(status_code=status, content={"detail": detail, **extra})


def _status_of(exc: SnnctlError) -> int:
    if isinstance(exc, StudioConflict):
        return 409
    if isinstance(exc, StudioBusy):
        return 429
    if isinstance(exc, (UnknownDOFError, InputFileNotFoundError)):
        return 404
    if isinstance(exc, ValueError):
        return 422
    return 400


def _add_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(WordSyntaxError)
    async def _word_error(request, exc):
        return _error(422, str(exc), line=exc.line, column=exc.column, context=exc.context,
                      expected=list(exc.expected), label=exc.label)

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request, exc):
        # pydantic's own errors echo the input, which may be NaN and not JSON: keep location and message only
        errors = [{"loc": [str(p) for p in e.get("loc", ())],
                   "msg": str(e.get("msg", "")).removeprefix("Value error, "),  # a message of our own validators
                   "type": str(e.get("type", ""))} for e in exc.errors()]
        text = "; ".join(f"{'.'.join(e['loc'][1:]) or e['loc'][0] if e['loc'] else 'request'}: {e['msg']}"
                         for e in errors) or "invalid request"
        return _error(422, f"invalid request: {text}", errors=errors)

    @app.exception_handler(SnnctlError)
    async def _snnctl_error(request, exc):
        return _error(_status_of(exc), str(exc))

    @app.exception_handler(HTTPException)
    async def _http_error(request, exc):
        # FastAPI answers a body its JSON reader gives up on with a bare "error parsing the body": say why
        detail, cause = str(exc.detail), exc.__cause__
        if isinstance(cause, RecursionError):
            detail = "invalid request: the JSON body is nested too deeply"
        elif isinstance(cause, UnicodeDecodeError):
            detail = "invalid request: the JSON body is not UTF-8 text"
        elif isinstance(cause, ValueError) and "digits" in str(cause):
            detail = "invalid request: the JSON body has a number of too many digits"
        return JSONResponse(status_code=exc.status_code, content={"detail": detail}, headers=exc.headers)


def create_app(motion: Any = None, controllers: str | Path | None = None, engine: Any = None, *,
               controllers_path: str | Path | None = None, max_retrains: int = 2, retrain_seconds: float = 0.9,
               node_modules: str | Path | None = None, token: str | None = None, require_token: bool = True,
               allowed_hosts: Any = "loopback", warm_up: bool = True, triggers: dict | None = None,
               inputs: dict[str, str | Path] | None = None) -> FastAPI:
    """Build the studio's FastAPI app.

    Parameters
    ----------
    motion : Motion, optional
        The clip to edit (default: the bundled walking clip).
    controllers : str or Path, optional
        A controller file to start from (the search layer's format); also the
        default place ``POST /api/session/save`` writes to. Its model parameters
        (and so its ``dt``) are the session's. When ``controllers_path`` names
        another file, ``controllers`` is an input: no Save writes over it.
    engine : object, optional
        The search adapter: an object with ``fit``, ``simulate``, ``save_session``,
        ``load_session`` and ``warm_up`` (default: :mod:`snnctl.studio.engine`).
    controllers_path : str or Path, optional
        Where ``POST /api/session/save`` writes (default: ``controllers``).
    max_retrains : int
        Retrains allowed to run at once; one more gets 429.
    retrain_seconds : float
        Default time budget of a retrain: the search stops before a generation
        that would end after it and keeps the best controller found. A request
        may ask for more.
    node_modules : Path, optional
        Folder holding three.js (default: :func:`find_node_modules`).
    token : str, optional
        The launch token the API requires (default: a new random one, at
        ``app.state.token``).
    require_token : bool
        False switches the token check off (``app.state.token`` is then None).
    allowed_hosts : "loopback", iterable of str, or None
        Host header values accepted: this machine's names (default), the given
        names, or any (None; only sensible with the token).
    warm_up : bool
        Warm the engine up in the background at start-up (default: yes).
    triggers : dict, optional
        DOF → ``(times, values)`` (clip clock, radians) to start from instead of the detected trigger points,
        e.g. the keyframes of ``snnctl studio --keyframes``.
    inputs : dict, optional
        The session's other input files, named by what they are (``{"motion file": "walk.bvh",
        "keyframes file": "keys.csv", "controller file": "walk.json"}``): no Save (nor Save as, even when
        asked to overwrite) writes over one of them, or over a link to one; 409, saying to use Save as.
    """
    if motion is None:
        motion = _motion.load_default_motion()
    if engine is None:
        from snnctl.studio import engine as default_engine

        engine = default_engine
    node_modules = find_node_modules() if node_modules is None else Path(node_modules)
    save_path = Path(controllers_path) if controllers_path is not None else (
        Path(controllers) if controllers is not None else None)
    state = StudioState(motion, engine, controllers=None if controllers is None else Path(controllers),
                        save_path=save_path, max_retrains=max_retrains, retrain_seconds=retrain_seconds,
                        triggers=triggers, inputs=inputs)
    static_files = {p.relative_to(STATIC_DIR).as_posix(): p.resolve()
                    for p in STATIC_DIR.rglob("*") if p.is_file() and p.suffix in MEDIA}
    vendor_files = {url: (node_modules / rel).resolve() for url, rel in VENDOR_FILES.items()}

    @contextlib.asynccontextmanager
    async def lifespan(app):
        state.closing = False
        warming = None
        if warm_up:
            state.warm.clear()
            state.warm_note = "warming up"
            state.warm_state = "warming"
            warming = asyncio.get_running_loop().run_in_executor(state.pool(), state.warm_up)
        yield
        state.shutdown()  # running retrains stop at their next poll
        if warming is not None and warming.done() and not warming.cancelled():
            warming.exception()  # already reported on stderr by warm_up

    # no /docs or /redoc: FastAPI's pages load their scripts from a CDN, and the studio loads nothing from
    # the network; the schema itself is at /openapi.json
    app = FastAPI(title="snnctl studio", version="1", lifespan=lifespan, docs_url=None, redoc_url=None,
                  description="Edit trigger points, retrain and re-simulate SNN joint controllers "
                              "(Polykretis et al. 2023, §4.5). Every /api request needs the launch token in the "
                              "X-Snnctl-Token header.")
    app.state.studio = state
    app.state.token = (token or new_token()) if require_token else None
    _add_error_handlers(app)
    app.include_router(pages_router(STATIC_DIR, static_files, vendor_files))
    app.include_router(api_router())
    hosts = LOOPBACK_HOSTS if allowed_hosts == "loopback" else allowed_hosts
    app.add_middleware(BodyLimit, limit=MAX_BODY_BYTES)
    app.add_middleware(Guard, token=app.state.token, allowed_hosts=hosts)
    return app
