"""The studio's HTTP routes: thin :class:`fastapi.APIRouter` handlers over :class:`~snnctl.studio.state.StudioState`.

:func:`api_router` makes the JSON API (``/api/...``); :func:`pages_router` the page and the fixed lists of
static and three.js files. Handlers find the state as ``request.app.state.studio``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, Body, Depends, Request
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
from snnctl.studio.security import token_cookie
from snnctl.studio.state import StudioState

__all__ = ["api_router", "pages_router", "get_state", "MEDIA"]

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


def _floats(a: Any) -> list:
    return [float(x) for x in np.asarray(a, dtype=float).ravel()]


def api_router() -> APIRouter:
    """The JSON API."""
    r = APIRouter(prefix="/api", responses={403: {"model": ErrorModel}})

    @r.get("/health", response_model=HealthModel)
    def health(st: State) -> HealthModel:
        engine = getattr(st.engine, "__name__", type(st.engine).__name__)
        return HealthModel(ok=True, motion=st.motion.name, engine=engine, warm=st.warm.is_set(), warm_note=st.warm_note)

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

    @r.put("/dofs/{dof}/triggers", response_model=DofDetail, responses=_ERRS)
    def put_triggers(dof: DofName, req: TriggersRequest, st: State) -> DofDetail:
        return st.set_triggers(dof, req.times, req.values)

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
                        headers={"Content-Disposition": f'attachment; filename="{st.motion.name}.controllers.json"'})

    @r.post("/session/load", response_model=SessionResult, responses={**_ERRS, **_BUSY, 413: {"model": ErrorModel}})
    def load(st: State, doc: Annotated[dict[str, Any],
             Body(description="the content of a controller file")]) -> SessionResult:
        return st.load(doc)

    @r.get("/export.bvh", responses={200: {"content": {"text/plain": {}}}})
    def export_bvh(st: State) -> Response:
        angles, _ = st.reconstruction()
        text = _motion.format_bvh(st.motion.with_angles(angles))
        return Response(text, media_type="text/plain; charset=utf-8",
                        headers={"Content-Disposition": f'attachment; filename="{st.motion.name}.reconstruction.bvh"'})

    return r


def pages_router(static_dir: Path, static_files: dict, vendor_files: dict) -> APIRouter:
    """The page, its static files and the three.js files (fixed lists: no request names a file path)."""
    r = APIRouter(include_in_schema=False)

    @r.get("/", response_class=HTMLResponse)
    def index(request: Request, token: str | None = None) -> FileResponse:
        resp = FileResponse(static_dir / "index.html", media_type="text/html")
        expected = request.app.state.token
        if expected is not None and token == expected:  # opened from the printed address: remember the token
            resp.set_cookie(token_cookie(request.headers.get("host", "")), expected, httponly=True, samesite="strict",
                            path="/")
        return resp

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
