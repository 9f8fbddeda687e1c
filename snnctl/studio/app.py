"""The studio's web app: a FastAPI application over one loaded motion (§4.5, Figs. 10–11).

State lives on the server, shared by every browser tab: per DOF the trigger
points, the controller word and its reconstruction. Every edit of a DOF bumps
that DOF's *generation*; a retrain remembers the generation it started from,
polls ``should_stop`` (the generation moved on, or the server is closing)
between generations of the search, and its result is applied only if the
generation is still the same — otherwise it answers 409 and the result is
discarded. Retrains run in a thread pool off the event loop; at most
``max_retrains`` run at once and one more is refused with 429. Request bodies
over :data:`~snnctl.studio.models.MAX_BODY_BYTES` are refused with 413 before
they are read.

Only the app's own static files (a fixed list, made at start-up), the
three.js files it needs (a fixed list) and the loaded motion (through the API)
are served; no request names a file path.
"""


import asyncio
import contextlib
import json
import os
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from fastapi import Body, FastAPI, Path as PathParam
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response

from snnctl.errors import (ControllerFileError, EngineUnavailableError, InputFileNotFoundError, MotionError,
                           SnnctlError, UnknownDOFError, WordSyntaxError)
from snnctl.studio import _motion
from snnctl.studio import engine as default_engine
from snnctl.studio.assets import VENDOR_FILES, find_node_modules
from snnctl.studio.models import (MAX_BODY_BYTES, DofDetail, DofSummary, ErrorModel, HealthModel, JointModel,
                                  MotionModel, RetrainRequest, RevisionModel, SessionResult, StateModel, TriggersRequest,
                                  UndoResult, WordErrorModel, WordRequest)

__all__ = ["create_app", "find_node_modules", "VENDOR_FILES", "STATIC_DIR"]

STATIC_DIR = Path(__file__).with_name("static")


_MEDIA = {".js": "text/javascript", ".css": "text/css", ".html": "text/html", ".png": "image/png",
          ".svg": "image/svg+xml", ".json": "application/json"}
_UNDO_DEPTH = 200
_TIME_TOL = 1e-6


# ---------------------------------------------------------------------------------------------------
# State


@dataclass(frozen=True)
class DofState:
    """One DOF in the studio; replaced (never mutated) on every edit, so old values serve as undo snapshots."""

    trigger_times: tuple
    trigger_values: tuple
    word: str | None = None
    genome: tuple | None = None
    error: float | None = None
    theta: np.ndarray | None = None       # frame times
    plot_t: np.ndarray | None = None
    plot_theta: np.ndarray | None = None
    n_evaluated: int = 0
    seed: int = 0
    stale: bool = False                   # triggers edited since the reconstruction was made
    seconds: float | None = None
    stopped: str = ""

    def with_outcome(self, out, *, seed):
        return replace(self, word=out.word, genome=out.genome, error=out.error, theta=np.asarray(out.theta),
                       plot_t=np.asarray(out.plot_t), plot_theta=np.asarray(out.plot_theta),
                       n_evaluated=out.n_evaluated, seed=seed, stale=False, seconds=out.seconds,
                       stopped=getattr(out, "stopped", ""))


class Superseded(Exception):
    """A retrain or simulation whose DOF was edited while it ran."""


class Session:
    """The shared, lock-protected state of one studio over one motion."""

    def __init__(self, motion):
        self.motion = motion
        self.lock = threading.RLock()
        self.dofs = {}
        for d in motion.dof_names:
            t, v = _motion.find_triggers(motion, d)
            self.dofs[d] = DofState(tuple(map(float, t)), tuple(map(float, v)))
        self.generation = {d: 0 for d in motion.dof_names}
        self.revision = 0
        self.undo = []
        self.closing = False

    def check_dof(self, dof):
        self.motion.dof_index(dof)  # UnknownDOFError with close matches
        return dof

    def bump(self, dof):
        """Start an edit of ``dof``: every running job on it becomes superseded. Return the new generation."""
        with self.lock:
            self.generation[dof] += 1
            return self.generation[dof]

    def commit(self, dof, new, *, generation=None, undoable=True):
        """Apply ``new`` to ``dof`` unless a newer edit started since ``generation``."""
        with self.lock:
            if generation is not None and self.generation[dof] != generation:
                raise Superseded(dof)
            if generation is None:
                self.generation[dof] += 1
            if undoable:
                self.undo.append((dof, self.dofs[dof]))
                del self.undo[:-_UNDO_DEPTH]
            self.dofs[dof] = new
            self.revision += 1


class _TimeBudget:
    """A retrain's time budget, checked before each generation of the search.

    It stops *before* a generation that would likely overrun: the longest
    generation so far is taken as the estimate of the next one.
    """

    def __init__(self, seconds):
        self.seconds = float(seconds)
        self.start = self.last = time.monotonic()
        self.longest = 0.0
        self.hit = False

    def spent(self):
        now = time.monotonic()
        self.longest = max(self.longest, now - self.last)
        self.last = now
        if now - self.start + self.longest > self.seconds:
            self.hit = True
        return self.hit


def _check_triggers(motion, times, values, dof):
    """Sort, deduplicate and check trigger times; return ``(times, values)`` tuples."""
    duration = float(motion.times[-1] - motion.times[0])
    t = np.asarray(times, dtype=float)
    bad = t[(t < -_TIME_TOL) | (t > duration + _TIME_TOL)]
    if bad.size:
        raise MotionError(f"{dof}: trigger time {bad[0]:g} s is outside the clip [0, {duration:g}] s")
    v = _motion.reference_at(motion, dof, t) if values is None else np.asarray(values, dtype=float)
    order = np.argsort(t, kind="stable")
    t, v = np.clip(t[order], 0.0, duration), v[order]
    keep = np.r_[True, np.diff(t) > _TIME_TOL]
    t, v = t[keep], v[keep]
    if t[0] > _TIME_TOL or t[-1] < duration - _TIME_TOL:
        raise MotionError(f"{dof}: the first trigger must be at 0 s and the last at the clip's end "
                          f"({duration:g} s), as in Algorithm 1; got {t[0]:g} s … {t[-1]:g} s")
    return tuple(map(float, t)), tuple(map(float, v))


# ---------------------------------------------------------------------------------------------------
# Responses


def _floats(a):
    return [float(x) for x in np.asarray(a, dtype=float).ravel()]


def _detail(session, dof):
    m = session.motion
    with session.lock:
        s = session.dofs[dof]
        gen = session.generation[dof]
        rev = session.revision
        can_undo = bool(session.undo)
    t = _motion.clip_time(m)
    return DofDetail(
        dof=dof, revision=rev, generation=gen, times=_floats(t), reference=_floats(m.dof(dof)),
        trigger_times=list(s.trigger_times), trigger_values=list(s.trigger_values),
        target=_floats(_motion.target_staircase(s.trigger_times, s.trigger_values, t)),
        has_controller=s.word is not None, stale=s.stale, word=s.word,
        genome=None if s.genome is None else list(s.genome), error=s.error, n_evaluated=s.n_evaluated,
        theta=None if s.theta is None else _floats(s.theta),
        plot_t=None if s.plot_t is None else _floats(s.plot_t),
        plot_theta=None if s.plot_theta is None else _floats(s.plot_theta), seconds=s.seconds, stopped=s.stopped,
        can_undo=can_undo)


def _reconstruction(session):
    """The reconstructed clip: fitted DOFs from their controllers, the others from the reference."""
    m = session.motion
    angles = np.array(m.angles, dtype=float)
    fitted = []
    with session.lock:
        for i, d in enumerate(m.dof_names):
            th = session.dofs[d].theta
            if th is not None:
                angles[:, i] = th
                fitted.append(d)
    return angles, fitted


def _error_response(status, detail, **extra):
    return JSONResponse(status_code=status, content={"detail": detail, **extra})


# ---------------------------------------------------------------------------------------------------
# Request-size limit (pure ASGI, so a body is refused before it is read into memory)


class _BodyLimit:
    def __init__(self, app, limit):
        self.app = app
        self.limit = limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        too_big = _error_response(413, f"request body too large: the limit is {self.limit} bytes")
        for k, v in scope.get("headers", ()):
            if k == b"content-length":
                try:
                    n = int(v)
                except ValueError:
                    return await _error_response(400, "malformed Content-Length header")(scope, receive, send)
                if n > self.limit:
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




# ---------------------------------------------------------------------------------------------------
# The app


def create_app(motion=None, controllers=None, engine=None, *, controllers_path=None, max_retrains=2,
               retrain_seconds=0.9, node_modules=None):
    """Build the studio's FastAPI app.

    Parameters
    ----------
    motion : Motion, optional
        The clip to edit (default: the bundled walking clip).
    controllers : str or Path, optional
        A controller file to start from (the search layer's format); also the
        default place ``POST /api/session/save`` writes to.
    engine : object, optional
        The search adapter: an object with ``fit``, ``simulate``, ``save_session``
        and ``load_session`` (default: :mod:`snnctl.studio.engine`).
    controllers_path : str or Path, optional
        Where ``POST /api/session/save`` writes (default: ``controllers``).
    max_retrains : int
        Retrains allowed to run at once; one more gets 429.
    retrain_seconds : float
        Default time budget of a retrain: the search stops before a generation
        that would end after it and keeps the best controller found (issue #7:
        a retrain answers in under a second). A request may ask for more.
    node_modules : Path, optional
        Folder holding three.js (default: :func:`find_node_modules`).
    """
    motion = _motion.load_default_motion() if motion is None else motion
    engine = default_engine if engine is None else engine
    node_modules = find_node_modules() if node_modules is None else Path(node_modules)
    session = Session(motion)
    save_path = Path(controllers_path) if controllers_path is not None else (
        Path(controllers) if controllers is not None else None)
    slots = threading.BoundedSemaphore(max_retrains)
    sim_slots = threading.BoundedSemaphore(max_retrains + 2)  # word edits: one simulation each
    pools = []  # the retrain thread pool, made on first use and again after a shutdown

    def get_pool():
        if not pools:
            pools.append(ThreadPoolExecutor(max_workers=max_retrains, thread_name_prefix="snnctl-studio-retrain"))
        return pools[0]
    static_files = {p.relative_to(STATIC_DIR).as_posix(): p.resolve()
                    for p in STATIC_DIR.rglob("*") if p.is_file() and p.suffix in _MEDIA}
    vendor_files = {url: (node_modules / rel).resolve() for url, rel in VENDOR_FILES.items()}

    def apply_entries(entries, *, undoable):
        """Check controller-file entries against the motion, simulate each, and apply them."""
        from snnctl.lang import parse_word

        prepared = []
        for e in entries:
            dof = e["dof"]
            if dof not in session.dofs:
                try:
                    session.check_dof(dof)
                except UnknownDOFError as exc:
                    raise ControllerFileError(f"controller for {exc}") from None
            if e.get("trigger_times") is None:  # fitted on another motion: keep this motion's triggers
                with session.lock:
                    times, values = session.dofs[dof].trigger_times, session.dofs[dof].trigger_values
            else:
                times, values = _check_triggers(motion, e["trigger_times"], e["trigger_values"], dof)
            try:
                word = parse_word(e["word"], source=f"<controller {dof}>")
            except WordSyntaxError as exc:
                raise ControllerFileError(f"controller for {dof}: {exc}") from None
            prepared.append((dof, times, values, word, int(e.get("seed", 0))))
        results = []
        for dof, times, values, word, seed in prepared:
            out = engine.simulate(motion, dof, word, times, values, seed=seed)
            results.append((dof, DofState(times, values).with_outcome(out, seed=seed)))
        for dof, st in results:
            session.commit(dof, st, undoable=undoable)
        return len(results)

    if controllers is not None:
        apply_entries(engine.load_session(Path(controllers), motion), undoable=False)

    @contextlib.asynccontextmanager
    async def lifespan(app):
        session.closing = False
        yield
        session.closing = True  # running retrains stop at their next poll
        while pools:
            pools.pop().shutdown(wait=False, cancel_futures=True)

    # no /docs or /redoc: FastAPI's pages load their scripts from a CDN, and the studio loads nothing from
    # the network; the schema itself is at /openapi.json
    app = FastAPI(title="snnctl studio", version="1", lifespan=lifespan, docs_url=None, redoc_url=None,
                  description="Edit trigger points, retrain and re-simulate SNN joint controllers "
                              "(Polykretis et al. 2023, §4.5).")
    app.state.session = session

    # --- errors: every bad request is a 4xx with a message -------------------------------------------
    @app.exception_handler(WordSyntaxError)
    async def _word_error(request, exc):
        return _error_response(422, str(exc), line=exc.line, column=exc.column, context=exc.context,
                               expected=list(exc.expected), label=exc.label)

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request, exc):
        # pydantic's own errors echo the input, which may be NaN and not JSON: keep location and message only
        errors = [{"loc": [str(p) for p in e.get("loc", ())], "msg": str(e.get("msg", "")), "type": str(e.get("type", ""))}
                  for e in exc.errors()]
        text = "; ".join(f"{'.'.join(e['loc'][1:]) or e['loc'][0] if e['loc'] else 'request'}: {e['msg']}"
                         for e in errors) or "invalid request"
        return _error_response(422, f"invalid request: {text}", errors=errors)

    @app.exception_handler(SnnctlError)
    async def _snnctl_error(request, exc):
        if isinstance(exc, EngineUnavailableError):
            status = 503
        elif isinstance(exc, (UnknownDOFError, InputFileNotFoundError)):
            status = 404
        elif isinstance(exc, ValueError):
            status = 422
        else:
            status = 400
        return _error_response(status, str(exc))

    errs = {404: {"model": ErrorModel}, 422: {"model": ErrorModel}}
    example = next((d for d in motion.dof_names if "knee" in d.lower()), motion.dof_names[0])
    DofName = Annotated[str, PathParam(description="a DOF of the loaded motion, named Joint.axis",
                                       examples=[example], max_length=200)]

    # --- pages and files -------------------------------------------------------------------------------
    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def index():
        return FileResponse(STATIC_DIR / "index.html", media_type="text/html")

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon():
        return Response(status_code=204)

    @app.get("/static/{name:path}", include_in_schema=False)
    def static(name: str):
        p = static_files.get(name)
        if p is None:
            return _error_response(404, f"no static file {name!r}")
        return FileResponse(p, media_type=_MEDIA[p.suffix])

    @app.get("/vendor/{name:path}", include_in_schema=False)
    def vendor(name: str):
        p = vendor_files.get(name)
        if p is None:
            return _error_response(404, f"no vendored file {name!r} (served: {', '.join(sorted(vendor_files))})")
        return FileResponse(p, media_type="text/javascript")

    # --- API -------------------------------------------------------------------------------------------
    @app.get("/api/health", response_model=HealthModel)
    def health():
        ok, note = getattr(engine, "available", lambda: (True, ""))()
        return HealthModel(ok=True, motion=motion.name, engine=getattr(engine, "__name__", type(engine).__name__),
                           engine_available=ok, engine_note=note)

    @app.get("/api/motion", response_model=MotionModel)
    def get_motion():
        sk = motion.skeleton
        return MotionModel(
            name=motion.name, fps=motion.fps, duration=motion.duration, times=_floats(_motion.clip_time(motion)),
            dof_names=list(motion.dof_names),
            joints=[JointModel(name=j.name, parent=j.parent, offset=j.offset, channels=list(j.channels),
                               end_site=j.end_site, dofs=list(j.dof_names)) for j in sk.joints],
            rotation_orders=dict(motion.rotation_orders), angles=np.asarray(motion.angles).tolist(),
            root_positions=np.asarray(motion.root_positions).tolist())

    @app.get("/api/revision", response_model=RevisionModel)
    def get_revision():
        return RevisionModel(revision=session.revision)

    @app.get("/api/state", response_model=StateModel)
    def get_state():
        angles, fitted = _reconstruction(session)
        with session.lock:
            dofs = [DofSummary(dof=d, has_controller=s.word is not None, error=s.error,
                               n_triggers=len(s.trigger_times), generation=session.generation[d], stale=s.stale)
                    for d, s in session.dofs.items()]
            return StateModel(revision=session.revision, dofs=dofs, fitted=fitted, angles=angles.tolist(),
                              can_undo=bool(session.undo), controllers_path=None if save_path is None else str(save_path))

    @app.get("/api/dofs/{dof}", response_model=DofDetail, responses=errs)
    def get_dof(dof: DofName):
        return _detail(session, session.check_dof(dof))

    @app.put("/api/dofs/{dof}/triggers", response_model=DofDetail, responses=errs)
    def put_triggers(dof: DofName, req: TriggersRequest):
        session.check_dof(dof)
        times, values = _check_triggers(motion, req.times, req.values, dof)
        with session.lock:
            old = session.dofs[dof]
            session.commit(dof, replace(old, trigger_times=times, trigger_values=values,
                                        stale=old.word is not None))
        return _detail(session, dof)

    @app.put("/api/dofs/{dof}/word", response_model=DofDetail,
             responses={**errs, 409: {"model": ErrorModel}, 422: {"model": WordErrorModel},
                        429: {"model": ErrorModel}})
    def put_word(dof: DofName, req: WordRequest):
        from snnctl.lang import parse_word

        session.check_dof(dof)
        word = parse_word(req.text, source=f"<word of {dof}>")
        if not sim_slots.acquire(blocking=False):
            return _error_response(429, f"too many simulations running (at most {max_retrains + 2} at once); "
                                        "try again in a moment")
        try:
            gen = session.bump(dof)
            with session.lock:
                st = session.dofs[dof]
            out = engine.simulate(motion, dof, word, st.trigger_times, st.trigger_values, seed=st.seed)
        finally:
            sim_slots.release()
        try:
            session.commit(dof, st.with_outcome(out, seed=st.seed), generation=gen)
        except Superseded:
            return _error_response(409, f"the word edit of {dof} was superseded by a newer edit; result discarded")
        return _detail(session, dof)

    @app.post("/api/dofs/{dof}/retrain", response_model=DofDetail,
              responses={**errs, 409: {"model": ErrorModel}, 429: {"model": ErrorModel},
                         503: {"model": ErrorModel}})
    async def retrain(dof: DofName, req: RetrainRequest | None = None):
        req = req or RetrainRequest()
        session.check_dof(dof)
        if not slots.acquire(blocking=False):
            return _error_response(429, f"too many retrains running (at most {max_retrains} at once); "
                                        "wait for one to finish and try again")
        try:
            gen = session.bump(dof)
            with session.lock:
                st = session.dofs[dof]
            budget = _TimeBudget(req.seconds if req.seconds is not None else retrain_seconds)

            def should_stop():
                return session.closing or session.generation[dof] != gen or budget.spent()

            def job():
                return engine.fit(motion, dof, st.trigger_times, st.trigger_values, limit=req.limit, eps=req.eps,
                                  seed=req.seed, should_stop=should_stop)

            out = await asyncio.get_running_loop().run_in_executor(get_pool(), job)
        finally:
            slots.release()
        if budget.hit:
            out = replace(out, stopped="time")
        try:
            session.commit(dof, st.with_outcome(out, seed=req.seed), generation=gen)
        except Superseded:
            return _error_response(409, f"the retrain of {dof} was superseded by a newer edit of {dof}; "
                                        "its result was discarded")
        return _detail(session, dof)

    @app.post("/api/undo", response_model=UndoResult, responses={409: {"model": ErrorModel}})
    def undo():
        with session.lock:
            if not session.undo:
                return _error_response(409, "nothing to undo")
            dof, old = session.undo.pop()
            session.generation[dof] += 1
            session.dofs[dof] = old
            session.revision += 1
            return UndoResult(dof=dof, revision=session.revision, can_undo=bool(session.undo))

    def _entries():
        with session.lock:
            return [dict(dof=d, genome=s.genome, word=s.word, error=s.error, trigger_times=list(s.trigger_times),
                         trigger_values=list(s.trigger_values), seed=s.seed, n_evaluated=s.n_evaluated)
                    for d, s in session.dofs.items() if s.word is not None]

    @app.post("/api/session/save", response_model=SessionResult, responses={409: {"model": ErrorModel}})
    def save():
        if save_path is None:
            return _error_response(409, "no controller file to save to: start the studio with --controllers FILE, "
                                        "or download the file from GET /api/session/controllers.json")
        entries = _entries()
        engine.save_session(save_path, motion, entries)
        return SessionResult(path=str(save_path), n_controllers=len(entries), revision=session.revision)

    @app.get("/api/session/controllers.json", responses={200: {"content": {"application/json": {}}}})
    def download():
        entries = _entries()
        with tempfile.TemporaryDirectory(prefix="snnctl-studio-") as tmp:
            p = Path(tmp) / "controllers.json"
            engine.save_session(p, motion, entries)
            data = p.read_bytes()
        return Response(data, media_type="application/json",
                        headers={"Content-Disposition": f'attachment; filename="{motion.name}.controllers.json"'})

    @app.post("/api/session/load", response_model=SessionResult, responses={**errs, 413: {"model": ErrorModel}})
    def load(doc: dict[str, Any] = Body(..., description="the content of a controller file")):
        with tempfile.TemporaryDirectory(prefix="snnctl-studio-") as tmp:
            p = Path(tmp) / "upload.controllers.json"
            p.write_text(json.dumps(doc), encoding="utf-8")
            entries = engine.load_session(p, motion)
        n = apply_entries(entries, undoable=True)
        return SessionResult(path=None, n_controllers=n, revision=session.revision)

    @app.get("/api/export.bvh", responses={200: {"content": {"text/plain": {}}}})
    def export_bvh():
        angles, _ = _reconstruction(session)
        text = _motion.format_bvh(motion.with_angles(angles))
        return Response(text, media_type="text/plain; charset=utf-8",
                        headers={"Content-Disposition": f'attachment; filename="{motion.name}.reconstruction.bvh"'})

    app.add_middleware(_BodyLimit, limit=MAX_BODY_BYTES)
    return app
