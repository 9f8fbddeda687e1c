"""The studio's HTTP routes: thin :class:`fastapi.APIRouter` handlers over :class:`~snnctl.studio.state.StudioState`.

:func:`api_router` makes the JSON API (``/api/...``); :func:`pages_router` the page and the fixed lists of
static and three.js files. Handlers find the state as ``request.app.state.studio``.
"""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path
from typing import Annotated, Any
from urllib.parse import quote

import numpy as np
from fastapi import APIRouter, Body, Depends, Query, Request
from fastapi import Path as PathParam
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response

from snnctl.studio import _motion
from snnctl.studio.models import (
    DofDetail,
    ErrorModel,
    FitAllModel,
    FitAllRequest,
    HealthModel,
    JointModel,
    KeysRequest,
    KeysResult,
    MotionModel,
    RetrainRequest,
    RevisionModel,
    SaveAsRequest,
    SessionResult,
    StateModel,
    TriggersRequest,
    UndoResult,
    WordErrorModel,
    WordRequest,
)
from snnctl.studio.security import page_policy
from snnctl.studio.state import StudioState

__all__ = ["api_router", "pages_router", "get_state", "MEDIA", "content_disposition", "MAX_FILENAME_CHARS"]

MEDIA = {".js": "text/javascript", ".css": "text/css", ".html": "text/html", ".png": "image/png",
         ".svg": "image/svg+xml", ".json": "application/json"}


def get_state(request: Request) -> StudioState:
    """The app's :class:`StudioState` (a FastAPI dependency)."""
    return request.app.state.studio


State = Annotated[StudioState, Depends(get_state)]
DofName = Annotated[str, PathParam(description="a DOF of the loaded motion, named Joint.axis",
                                   examples=["RightKnee.z"], max_length=200)]
_ERRS: dict = {403: {"model": ErrorModel}, 404: {"model": ErrorModel}, 422: {"model": ErrorModel}}
_BUSY: dict = {409: {"model": ErrorModel}, 429: {"model": ErrorModel}}


MAX_FILENAME_CHARS = 150
"""Longest file name a download suggests (a long motion name is shortened to fit)."""
_NOT_PLAIN = re.compile(r"[^A-Za-z0-9._-]")


def _floats(a: Any) -> list:
    return [float(x) for x in np.asarray(a, dtype=float).ravel()]


def _printable(c: str) -> bool:
    # control, format, surrogate, private and unassigned code points, line breaks and odd spaces go; so do
    # path separators, which a browser would turn into folders or refuse
    return c == " " or (unicodedata.category(c)[0] not in "CZ" and c not in "/\\")


def content_disposition(stem: str, suffix: str) -> str:
    r"""An RFC 6266 ``Content-Disposition: attachment`` value for the file ``stem + suffix``.

    ``filename=`` is an ASCII fallback (every character but letters, digits, ``.``, ``_`` and ``-`` becomes
    ``_``); ``filename*=`` is the UTF-8 name, percent-encoded (RFC 8187). Characters that cannot be in a file
    name (control characters, line breaks, path separators) become ``_`` in both, and a long ``stem`` is cut
    so the name has at most :data:`MAX_FILENAME_CHARS` characters. No character of ``stem`` reaches the
    header unencoded, so a name cannot add parameters or headers.

    >>> content_disposition('wälk "1"; x', ".bvh")
    'attachment; filename="w_lk__1___x.bvh"; filename*=UTF-8\'\'w%C3%A4lk%20%221%22%3B%20x.bvh'
    >>> content_disposition("a\r\nSet-Cookie: x", ".json")
    'attachment; filename="a__Set-Cookie__x.json"; filename*=UTF-8\'\'a__Set-Cookie%3A%20x.json'
    """
    clean = "".join(c if _printable(c) else "_" for c in unicodedata.normalize("NFC", stem)).strip(" .")
    name = (clean or "motion")[:max(1, MAX_FILENAME_CHARS - len(suffix))] + suffix
    return f"attachment; filename=\"{_NOT_PLAIN.sub('_', name)}\"; filename*=UTF-8''{quote(name, safe='')}"


def api_router() -> APIRouter:
    """The JSON API."""
    r = APIRouter(prefix="/api", responses={403: {"model": ErrorModel}})

    @r.get("/health", response_model=HealthModel)
    def health(st: State) -> HealthModel:
        engine = getattr(st.engine, "__name__", type(st.engine).__name__)
        return HealthModel(ok=True, motion=st.motion.name, engine=engine, warm=st.warm.is_set(),
                           warm_state=st.warm_state, warm_note=st.warm_note)

    @r.get("/motion", response_model=MotionModel)
    def get_motion(st: State) -> MotionModel:
        m = st.motion
        return MotionModel(
            name=m.name, fps=m.fps, duration=m.duration, times=_floats(_motion.clip_time(m)),
            dof_names=list(m.dof_names),
            joints=[JointModel(name=j.name, parent=j.parent, offset=j.offset, channels=list(j.channels),
                               end_site=j.end_site, dofs=list(j.dof_names)) for j in m.skeleton.joints],
            rotation_orders=dict(m.rotation_orders), angles=np.asarray(m.angles).tolist(),
            root_positions=np.asarray(m.root_positions).tolist())

    @r.get("/revision", response_model=RevisionModel)
    def get_revision(st: State) -> RevisionModel:
        return RevisionModel(revision=st.revision)

    @r.get("/state", response_model=StateModel)
    def get_state_(st: State) -> StateModel:
        return st.summary()

    @r.get("/dofs/{dof}", response_model=DofDetail, responses=_ERRS)
    def get_dof(dof: DofName, st: State) -> DofDetail:
        return st.detail(st.check_dof(dof))

    @r.put("/dofs/{dof}/triggers", response_model=DofDetail, responses={**_ERRS, **_BUSY})
    def put_triggers(dof: DofName, req: TriggersRequest, st: State) -> DofDetail:
        return st.set_triggers(dof, req.times, req.values)

    @r.put("/keys", response_model=KeysResult, responses={**_ERRS, **_BUSY})
    def put_keys(req: KeysRequest, st: State) -> KeysResult:
        """New keys for several DOFs at once (one undo step); every fitted one's in-betweens are regenerated."""
        show = None if req.show is None else st.check_dof(req.show)
        summary = st.set_keys({dof: (k.times, k.values) for dof, k in req.dofs.items()})
        return KeysResult(state=summary, dof=None if show is None else st.detail(show))

    @r.put("/dofs/{dof}/word", response_model=DofDetail,
           responses={**_ERRS, **_BUSY, 422: {"model": WordErrorModel}})
    def put_word(dof: DofName, req: WordRequest, st: State) -> DofDetail:
        return st.set_word(dof, req.text)

    @r.post("/dofs/{dof}/retrain", response_model=DofDetail, responses={**_ERRS, **_BUSY})
    async def retrain(dof: DofName, st: State, req: RetrainRequest | None = None) -> DofDetail:
        return await st.retrain(dof, req or RetrainRequest())

    @r.post("/undo", response_model=UndoResult, responses={409: {"model": ErrorModel}})
    def undo(st: State) -> UndoResult:
        return st.undo()

    @r.post("/fit-all", response_model=FitAllModel, responses=_BUSY)
    def fit_all(st: State, req: FitAllRequest | None = None) -> FitAllModel:
        return st.start_fit_all(seed=(req or FitAllRequest()).seed)

    @r.get("/fit-all", response_model=FitAllModel)
    def fit_all_status(st: State) -> FitAllModel:
        return st.fit_all_status()

    @r.post("/fit-all/cancel", response_model=FitAllModel)
    def fit_all_cancel(st: State) -> FitAllModel:
        return st.cancel_fit_all()

    @r.post("/session/save", response_model=SessionResult, responses={409: {"model": ErrorModel}})
    def save(st: State) -> SessionResult:
        return st.save()

    @r.post("/session/save-as", response_model=SessionResult, responses={**_ERRS, 409: {"model": ErrorModel}})
    def save_as(req: SaveAsRequest, st: State) -> SessionResult:
        return st.save_as(req.name, overwrite=req.overwrite)

    @r.get("/session/controllers.json", responses={200: {"content": {"application/json": {}}}})
    def download(st: State) -> Response:
        return Response(st.download(), media_type="application/json",
                        headers={"Content-Disposition": content_disposition(st.motion.name, ".controllers.json")})

    @r.post("/session/load", response_model=SessionResult, responses={**_ERRS, **_BUSY, 413: {"model": ErrorModel}})
    def load(st: State, doc: Annotated[dict[str, Any], Body(description="the content of a controller file")],
             name: Annotated[str | None, Query(max_length=MAX_FILENAME_CHARS,
                                               description="the uploaded file's name, for messages")] = None
             ) -> SessionResult:
        return st.load(doc, name=name)

    @r.get("/export.bvh", responses={200: {"content": {"text/plain": {}}}})
    def export_bvh(st: State) -> Response:
        angles, _ = st.reconstruction()
        text = _motion.format_bvh(st.motion.with_angles(angles))
        return Response(text, media_type="text/plain; charset=utf-8",
                        headers={"Content-Disposition": content_disposition(st.motion.name, ".reconstruction.bvh")})

    return r


def pages_router(static_dir: Path, static_files: dict, vendor_files: dict) -> APIRouter:
    """The page, its static files and the three.js files (fixed lists: no request names a file path).

    The page is the same static HTML for everyone (it holds no data and needs no token; its script reads the
    token from the address's fragment), sent with its :func:`~snnctl.studio.security.page_policy`.
    """
    r = APIRouter(include_in_schema=False)
    page = (static_dir / "index.html").read_bytes()
    policy = page_policy(page.decode("utf-8"))

    @r.get("/", response_class=HTMLResponse)
    def index() -> Response:
        return Response(page, media_type="text/html; charset=utf-8", headers={"Content-Security-Policy": policy})

    @r.get("/favicon.ico")
    def favicon() -> Response:
        return Response(status_code=204)

    @r.get("/static/{name:path}")
    def static(name: str) -> Response:
        p = static_files.get(name)
        if p is None:
            return JSONResponse(status_code=404, content={"detail": f"no static file {name!r}"})
        return FileResponse(p, media_type=MEDIA[p.suffix])

    @r.get("/vendor/{name:path}")
    def vendor(name: str) -> Response:
        p = vendor_files.get(name)
        if p is None:
            return JSONResponse(status_code=404, content={
                "detail": f"no vendored file {name!r} (served: {', '.join(sorted(vendor_files))})"})
        return FileResponse(p, media_type="text/javascript")

    return r
