"""Fitting a whole character: one controller per DOF, DOFs in parallel.

The DOFs go to a :class:`concurrent.futures.Executor`: a pool of worker processes on this machine by default,
or a Dask cluster — a ``dask.distributed`` scheduler address or Client — through the Client's
``concurrent.futures`` executor. Both run the same code path: submit one :func:`_fit_one` per DOF, collect
results as they finish, and write the controller file after each (atomically, under a lock, merged with what
another fit of the same file wrote meanwhile), so an interrupted fit (Ctrl-C, SIGTERM, a killed worker or
main process) loses no finished DOF and resumes from the file. The file lists DOFs in sorted order, so the
same seed gives the same bytes whatever the number of workers or the scheduler.

The local pool is persistent: started once per process (forked where that is safe, else spawned; a spawned
worker loads the compiled simulator from numba's on-disk cache when it starts), reused by every later fit — the
next clip of a batch, the next call — and shut down at exit. Workers watch their parent and exit within a fraction
of a second when it dies, even by
``kill -9``, so no process is left behind holding the caller's output pipes.
"""

from __future__ import annotations

import atexit
import concurrent.futures as cf
import os
import re
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from snnctl.errors import MotionError, SchedulerError, SearchError, SnnctlError
from snnctl.limits import check_dof_seconds, cpu_count
from snnctl.motion.error import SEARCH_ERROR
from snnctl.search.astar import fit_dof
from snnctl.search.controllers import ControllerEntry, ControllerSet, load_controllers, merge_controllers
from snnctl.search.settings import SEARCH_PRESETS, Execution, SearchSettings
from snnctl.search.task import (
    make_family_task,
    make_task,
    shared_ease,
    with_drive,
)
from snnctl.sim import ABSOLUTE_PARAMS, DEFAULT_PARAMS, Params

if TYPE_CHECKING:
    from snnctl.motion import Motion

__all__ = ["fit_character", "run_tasks", "connect", "check_scheduler", "character_dofs", "warm_simulator",
           "start_pool", "shutdown_pool"]

_PARENT_POLL_S = 0.2


def character_dofs(motion: Motion, dofs: Iterable[str] | None = None) -> list[str]:
    """The DOFs to fit: all of the motion's (rotation) DOFs, or the chosen ones, checked."""
    if dofs is None:
        return list(motion.dof_names)
    return [motion.dof_names[motion.dof_index(d)] for d in dofs]


def _fit_one(task, settings, options):
    r = fit_dof(task, settings, **options)
    # the file's error is always the per-sample ERR, whatever objective ranked the candidates
    err = r.error if options.get("error") is None else float(SEARCH_ERROR(task.reference, r.theta))
    return ControllerEntry(task.dof, spec=r.spec, error=err, trigger_times=tuple(map(float, task.triggers.times)),
                           trigger_values=tuple(map(float, task.triggers.values)), n_evaluated=r.n_evaluated)


_ADDRESS = re.compile(r"(?:(?P<proto>tcp|tls|ws|wss|inproc|ucx)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s/:\[\]]+)"
                      r":(?P<port>\d{1,5})/?")

_CHECK = ("check the address (a Dask scheduler listens on port 8786 by default; 8787 is its dashboard) and that "
          "the scheduler runs")


def _identity(address: str, timeout: float) -> Any:
    """The reply of whatever listens at ``address`` to Dask's ``identity`` request, within ``timeout`` seconds.

    Dask's own connect waits for the peer's handshake without a time limit: a server that accepts and says
    nothing, or answers in another protocol, kept it waiting for minutes. Here the whole exchange (connection,
    handshake, reply) runs under one deadline, in a thread of its own so that a caller's running event loop
    (Jupyter) is not in the way. Raises ``TimeoutError``, or whatever the peer's answer made Dask raise.
    """
    import asyncio

    from distributed.comm import connect as comm_connect

    async def ask() -> Any:
        comm = await comm_connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out["reply"] = asyncio.run(asyncio.wait_for(ask(), timeout))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            out["error"] = exc

    t = threading.Thread(target=run, daemon=True, name="snnctl-scheduler-probe")
    t.start()
    t.join(timeout + 1.0)  # the coroutine is cancelled at the deadline; the margin is for the loop to stop
    if t.is_alive():
        raise TimeoutError(f"no reply within {timeout:g} s")
    if "error" in out:
        raise out["error"]
    return out["reply"]


def check_scheduler(scheduler: str, timeout: float = 10.0) -> None:
    """Refuse, within ``timeout`` seconds, an address that is not a Dask scheduler's, with :class:`SchedulerError`.

    The address must be ``[PROTOCOL://]HOST:PORT``; over TCP something must accept the connection and answer
    Dask's ``identity`` request as a scheduler. A port nobody listens on, a web server, a server that accepts
    and says nothing and one that sends anything else are all told apart from a scheduler within the time.

    >>> check_scheduler("not an address")
    Traceback (most recent call last):
    ...
    snnctl.errors.SchedulerError: 'not an address' is not a Dask scheduler address; allowed: [tcp://]HOST:PORT, ...
    """
    m = _ADDRESS.fullmatch(scheduler.strip()) if isinstance(scheduler, str) else None
    if m is None or not 0 < int(m["port"]) < 65536:
        raise SchedulerError(f"{scheduler!r} is not a Dask scheduler address; allowed: [tcp://]HOST:PORT, "
                             "e.g. tcp://127.0.0.1:8786")
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not 0 < timeout < 1e6:
        raise SchedulerError(f"scheduler_timeout = {timeout!r}; allowed: a number of seconds > 0 (and < 1e6)")
    if (m["proto"] or "tcp") != "tcp":
        return
    host, port = m["host"].strip("[]"), int(m["port"])
    deadline = time.monotonic() + timeout
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        reason = exc.strerror or str(exc) or "timed out"
        raise SchedulerError(f"cannot reach the Dask scheduler at {scheduler!r} ({reason}); {_CHECK}") from None
    try:
        reply = _identity(f"tcp://{m['host']}:{port}", max(deadline - time.monotonic(), 0.1))
    except TimeoutError:  # asyncio's is the builtin since Python 3.11
        raise SchedulerError(f"no Dask scheduler answered at {scheduler!r} within {timeout:g} s: something accepts "
                             "connections there but did not reply as a Dask scheduler (a web server, another "
                             f"service?); {_CHECK}") from None
    except OSError:
        raise SchedulerError(f"{scheduler!r} closed the connection without answering as a Dask scheduler; "
                             f"{_CHECK}") from None
    except Exception:  # noqa: BLE001 - any answer Dask cannot read means it is not a scheduler
        raise SchedulerError(f"{scheduler!r} is not a Dask scheduler: it answered in another protocol; "
                             f"{_CHECK}") from None
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        what = (f"is a Dask {kind}, not the scheduler" if isinstance(kind, str) and kind.isidentifier() else
                "is not a Dask scheduler (its reply does not say it is one)")
        raise SchedulerError(f"{scheduler!r} {what}; {_CHECK}")


def connect(scheduler: str, *, timeout: float = 10.0) -> Any:
    """A ``dask.distributed.Client`` for ``scheduler`` (an address), or :class:`SchedulerError` within ``timeout``
    seconds (:func:`check_scheduler`, then the Client's own connection, under one deadline)."""
    deadline = time.monotonic() + timeout
    check_scheduler(scheduler, timeout)
    from distributed import Client

    out: dict[str, Any] = {}
    late = threading.Event()

    def run() -> None:
        try:
            client = Client(scheduler, timeout=max(deadline - time.monotonic(), 0.1), set_as_default=False)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            out["error"] = exc
            return
        out["client"] = client
        if late.is_set():  # the caller gave up meanwhile: do not leave the connection open
            client.close()

    t = threading.Thread(target=run, daemon=True, name="snnctl-scheduler-connect")
    t.start()
    t.join(max(deadline - time.monotonic(), 0.1) + 1.0)
    if t.is_alive():
        late.set()
        if "client" in out:
            out["client"].close()
        raise SchedulerError(f"the Dask scheduler at {scheduler!r} did not accept a client within {timeout:g} s; "
                             f"{_CHECK}")
    if "error" in out:
        exc = out["error"]
        if isinstance(exc, (OSError, TimeoutError, ValueError)):
            raise SchedulerError(f"cannot reach the Dask scheduler at {scheduler!r} within {timeout:g} s ({exc}); "
                                 f"{_CHECK}") from None
        raise exc
    return out["client"]


def _simulator_compiled() -> bool | None:
    """Whether the compiled simulator is loaded here or waits in numba's cache (``None`` if unknown).

    The cache is looked for as numba lays it out (an index file ``kernel._loop-LINE.pyXY.nbi`` in the folder
    its dispatcher's ``stats.cache_path`` names); a stale index still says "compiled", which only skips the
    notice.
    """
    try:
        from snnctl.sim import kernel

        disp = kernel._compiled
        if disp.signatures:
            return True
        folder = disp.stats.cache_path
        if folder is None:  # caching off
            return False
        name = f"{Path(kernel.__file__).stem}.{disp.py_func.__name__}-*.nbi"
        return any(Path(folder).glob(name))
    except (AttributeError, OSError, TypeError):  # a numba without these attributes: say nothing, do not guess
        return None


def warm_simulator(*, announce: bool = False) -> None:
    """Load (or compile, once per machine) the reference simulator's compiled loop in this process.

    With ``announce``, a line on standard error says so when it must compile (about 15 s, once).
    """
    from snnctl.lang import genome_to_word
    from snnctl.network import word_to_graph
    from snnctl.sim import simulate

    if announce and _simulator_compiled() is False:
        print("compiling the simulator (once per machine; about 15 s)...", file=sys.stderr, flush=True)
    G = word_to_graph(genome_to_word([1, 0, 1, 1, 0, 15, 15]))
    simulate([G, G], [[0.0, 0.1, 0.2]] * 2, spikes=False)


def _watch_parent(parent):
    while True:
        if os.getppid() != parent:
            os._exit(1)
        threading.Event().wait(_PARENT_POLL_S)


def _worker_init(parent):
    """Start of a pool worker: exit with the parent, leave Ctrl-C and SIGTERM to it, load the compiled simulator."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the workers when it is interrupted
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="snnctl-parent-watch").start()
    warm_simulator()


_POOL: dict[str, Any] = {"executor": None, "workers": 0}
_POOL_LOCK = threading.Lock()


def _start_method():
    """``fork`` where it is safe — POSIX, and no other thread in this process — else ``spawn``.

    A forked worker starts in milliseconds with the simulator already loaded and this process's caches warm; a
    spawned one imports snnctl afresh (about a second of CPU each). Forking a process that runs other threads
    can copy a lock some thread holds, so then the workers are spawned. The command line's signal watchdog
    (:func:`snnctl._io.catch_signals`) does not count: it waits on a pipe and holds no lock.
    """
    import multiprocessing

    from snnctl._io import WATCH_THREAD

    others = [t for t in threading.enumerate() if t is not threading.current_thread() and t.name != WATCH_THREAD]
    if "fork" in multiprocessing.get_all_start_methods() and not others:
        return "fork"
    return "spawn"


def _local_pool(n):
    """The persistent pool of ``n`` worker processes (started, or restarted with a new size, on demand)."""
    import multiprocessing

    with _POOL_LOCK:
        ex = _POOL["executor"]
        if ex is not None and _POOL["workers"] == n and not getattr(ex, "_broken", False):
            return ex
        if ex is not None:
            ex.shutdown(wait=False, cancel_futures=True)
        method = _start_method()
        ex = cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context(method),
                                    initializer=_worker_init, initargs=(os.getpid(),))
        _POOL.update(executor=ex, workers=n)
    if method == "fork":  # start every worker now, while this process still runs one thread
        list(ex.map(_pid, range(n)))
    return ex


def _pid(_=None):
    return os.getpid()


def start_pool(workers: int | None = None) -> int:
    """Start (or reuse) the persistent local pool and wait until its workers are ready; return their count."""
    n = workers or cpu_count()
    ex = _local_pool(n)
    pids = set(ex.map(_pid, range(4 * n)))
    return len(pids)


def shutdown_pool(*, kill: bool = False) -> None:
    """Stop the persistent local pool (``kill``: at once, dropping work in progress)."""
    with _POOL_LOCK:
        ex, _POOL["executor"], _POOL["workers"] = _POOL["executor"], None, 0
    if ex is None:
        return
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    if kill:
        for p in procs:
            p.terminate()
        for p in procs:
            p.join(2.0)


atexit.register(shutdown_pool)


_EXTRAS = ("error", "tool")  # a record's keys besides the settings: the objective's repr, the writing tool


def _record_settings(record: dict[str, Any]) -> SearchSettings | None:
    """The settings a file's ``search`` record holds, or ``None`` when it holds no whole settings (a studio's)."""
    try:
        return SearchSettings.from_dict({k: v for k, v in record.items() if k not in _EXTRAS})
    except SnnctlError:
        return None


def _check_resumable(out, have, want, seed):
    """Refuse to resume a controller file fitted with other settings (its DOFs would not match the new ones)."""
    file_seed = next((e.seed for e in have.entries.values()), seed)
    detail = [f"{k}: file {getattr(have, k)!r}, now {getattr(want, k)!r}" for k in ("dt", "backend")
              if getattr(have, k) != getattr(want, k)]
    mine, theirs = _record_settings(want.search), _record_settings(have.search)
    if theirs is None:
        detail.append(f"search: file {have.search!r}, now {want.search!r}")
    elif theirs != mine:
        detail.append("search: " + "; ".join(f"{k} file {getattr(theirs, k)!r}, now {getattr(mine, k)!r}"
                                             for k in SearchSettings.__dataclass_fields__
                                             if getattr(theirs, k) != getattr(mine, k)))
    if have.search.get("error") != want.search.get("error"):
        detail.append(f"objective: file {have.search.get('error')!r}, now {want.search.get('error')!r}")
    if file_seed != seed:
        detail.append(f"seed: file {file_seed!r}, now {seed!r}")
    changed = [k for k in want.params if have.params.get(k) != want.params[k]]
    if changed:
        detail.append("model parameters: " + ", ".join(changed))
    if detail:
        raise SearchError(f"{out} was fitted with other settings ({'; '.join(detail)}); resuming would mix "
                          "controllers of both: choose another output file, or delete it to start again")


def _family_motion(motions):
    """A stand-in with the family's name (``walk+turn_left0``) and the first member's DOFs and duration."""
    from dataclasses import replace

    return replace(motions[0], name="+".join(m.name for m in motions))


def _new_set(motion, backend, params, record):
    return ControllerSet(entries={}, motion=motion.name, duration=float(motion.duration), dt=params.dt,
                         params=asdict(params), backend=backend, search=record)


def fit_character(motion: Motion | Sequence[Motion], settings: SearchSettings = SEARCH_PRESETS["refine"], *,
                  dofs: Iterable[str] | None = None, seed: int = 0, params: Params | None = None,
                  out: str | os.PathLike[str] | None = None, trigger_mode: str = "auto",
                  error: Callable[..., Any] | None = None, execution: Execution = Execution()) -> ControllerSet:
    """Fit one controller per DOF of ``motion`` — or of a family of motions at once.

    Parameters
    ----------
    motion : snnctl.motion.Motion, or a list of them
        A list fits one controller per DOF that serves every motion of the family (the mean of their per-sample
        ERRs; see :class:`snnctl.search.FamilyTask`); the controller file is named after the family
        (``walk+turn_left0+turn_right0``).
    settings : SearchSettings
        The search and its settings (:data:`~snnctl.search.SEARCH_PRESETS`; see :func:`fit_dof`), stored in the
        controller file. Its ``ease`` says how the eased drive's tangents are chosen (``drive="ease"`` only):
        ``"own"`` (default): each DOF's pair, fitted on its motion (a family's pooled over its members).
        ``"directional"``: each DOF's pair for its rising segments and one for its falling ones
        (:func:`snnctl.search.task.directional_ease`): a lower ERR, but the drive alone then does about as well
        as the SNN (docs/model.md, "The drive"). ``"shared"``: one pair for the whole character, fitted on every
        DOF being fitted (:func:`snnctl.search.task.shared_ease`; a resumed or extended fit keeps the one already
        in ``out``), a gene shared across DOFs: the own fits are worse, the transfers no better (docs/model.md,
        "Transfer: what bounds it"). ``"coarticulated"``: a pair per direction and two co-articulation gains
        (:func:`snnctl.search.task.coarticulated_ease`): the speed of the neighbouring segment carries across
        each key (docs/model.md, "Co-articulation"). Two or four numbers from 0 to 3 (or six, with the gains) set it
        (:func:`snnctl.motion.drive.check_ease`), e.g. ``(0, 0)`` for smoothstep.
    dofs : list of str, optional
        DOFs to fit (default: every rotation DOF).
    seed : int
        Seed of the motor weights, 0 .. 2**63 - 1.
    params : Params, optional
        Model parameters (default: the settings' units' own).
    out : path, optional
        Controller file, written after each finished DOF under a lock (merged with DOFs another fit wrote
        meanwhile); if it exists and holds controllers fitted on the same motion with the same settings, its
        finished DOFs are kept (resume).
    trigger_mode : {"auto", "exact", "robust"}
        Trigger detector per DOF (see :func:`snnctl.search.task.make_task`).
    error : callable, optional
        The search's objective (see :func:`fit_dof`; picklable, e.g.
        :class:`snnctl.motion.realism.PositionVelocityError`); its repr is stored in the file's search settings.
    execution : Execution
        How the fit runs (:class:`~snnctl.search.settings.Execution`): the backend, worker processes or a Dask
        scheduler, and the progress bar (DOFs fitted, best error so far, time left; DOFs that cannot be fitted
        are not counted).

    Returns
    -------
    ControllerSet

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> cs = fit_character(load_bundled("walk"), SEARCH_PRESETS["refine"].replace(limit=3, tune=False),
    ...                    dofs=["RightKnee.z", "Neck.z"], execution=Execution(workers=1, progress=False))
    >>> sorted(cs.entries), sorted(cs.skipped)
    (['RightKnee.z'], ['Neck.z'])
    """
    if not isinstance(settings, SearchSettings):
        raise SearchError(f"settings is a {type(settings).__name__}; allowed: a SearchSettings "
                          "(SEARCH_PRESETS[name], or SearchSettings.preset(name, ...))")
    if not isinstance(execution, Execution):
        raise SearchError(f"execution is a {type(execution).__name__}; allowed: a snnctl.search.Execution")
    record = settings.to_dict()
    if error is not None:
        record["error"] = repr(error)
    if params is None:
        params = ABSOLUTE_PARAMS if settings.units == "absolute" else DEFAULT_PARAMS
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise SearchError(f"seed = {seed!r}; allowed: a whole number 0 .. 2**63-1")
    backend, scheduler, client, progress = execution.backend, execution.scheduler, execution.client, execution.progress
    if scheduler is not None and client is None:
        check_scheduler(scheduler, execution.scheduler_timeout)  # before anything is written
    family: list[Motion] | None = None
    if isinstance(motion, (list, tuple)):  # one controller per DOF that serves every motion of the family
        family = list(motion)
        if not family:
            raise SearchError("no motion to fit: give one motion or a list of motions (a family)")
        for m in family[1:]:
            if set(m.dof_names) != set(family[0].dof_names):
                raise SearchError(f"the motions of a family must have the same DOFs: {m.name!r} differs from "
                                  f"{family[0].name!r}")
        one = family[0] if len(family) == 1 else _family_motion(family)
        if len(family) == 1:
            family = None
    else:
        one = motion
    if not one.duration > 0:
        raise SearchError(f"{one.name}: the motion has one frame (it lasts 0 s); a fit needs a motion over time")
    names = character_dofs(one, dofs)
    check_dof_seconds(one.name, dofs=len(names), duration=sum(m.duration for m in family) if family else one.duration)
    existing = load_controllers(out) if out is not None and Path(out).exists() else None
    if existing is not None and not existing.fitted_on(one):
        raise SearchError(f"{out} holds controllers of motion {existing.motion!r} ({existing.duration:g} s), "
                          f"not of {one.name!r} ({one.duration:g} s); choose another output file")
    new = _new_set(one, backend, params, record)
    if existing is not None:
        _check_resumable(out, existing, new, seed)
    cs = existing if existing is not None else new
    tasks: list[Any] = []
    for d in names:
        if d in cs.entries or d in cs.skipped:
            continue
        try:
            if family is None:
                tasks.append(make_task(one, d, params=params, trigger_mode=trigger_mode,
                                       drive=settings.drive, lead=settings.lead))
            else:
                tasks.append(make_family_task(family, d, params=params, trigger_mode=trigger_mode,
                                              drive=settings.drive, lead=settings.lead))
        except MotionError as exc:
            cs = cs.with_skipped(d, str(exc))
    ease = settings.ease
    if ease == "shared" and tasks:  # a resumed or extended fit keeps the one the file's DOFs share
        kept = sorted((e.dof, e.ease) for e in cs.entries.values() if e.ease is not None)
        pair = kept[0][1] if kept else shared_ease(tasks)
        tasks = [with_drive(t, "ease", t.lead, pair) for t in tasks]
    # every other policy fit_dof applies to its task itself (with_ease_policy): not here as well
    # what each DOF's search needs: no client, bar or scheduler travels to a worker
    options = dict(seed=seed, params=params, error=error,
                   execution=Execution(backend=backend, batched=execution.batched, prune=execution.prune,
                                       progress=False))
    if out is not None:
        cs = merge_controllers(out, cs)
    # the bar counts the DOFs that get a controller: those already in the file, then each one fitted
    to_fit = [d for d in names if d not in cs.skipped]
    done_before = sum(d in cs.entries for d in to_fit)
    bar: Any = None
    own_bar = False
    if hasattr(progress, "update"):
        bar = progress
        n_skipped = len(names) - len(to_fit)
        if n_skipped and getattr(bar, "total", None) is not None:
            bar.total -= n_skipped
            if hasattr(bar, "refresh"):
                bar.refresh()
        bar.update(done_before)
    if not tasks:
        return cs

    def start() -> None:  # once the simulator is ready and the workers are there
        nonlocal bar, own_bar
        if progress and bar is None:
            from tqdm import tqdm

            bar, own_bar = tqdm(total=len(to_fit), initial=done_before, unit="DOF",
                                desc=f"fit {one.name}", dynamic_ncols=True), True

    best = min((e.error for e in cs.entries.values() if e.error is not None), default=None)

    def done(entry):
        nonlocal cs, best
        cs = cs.with_entry(entry)
        best = entry.error if best is None else min(best, entry.error)
        if out is not None:
            cs = merge_controllers(out, cs)
        if bar is not None:
            bar.set_postfix_str(f"best ERR {best:.3f}, last {entry.dof} {entry.error:.3f}")
            bar.update(1)

    def saved() -> str:
        return (f"{len(cs.entries)} DOFs are saved" + (f" in {out}: run the same command again to resume" if out
                                                       else ""))

    try:
        run_tasks(tasks, settings, options, execution, done, start=start, saved=saved)
    finally:
        if own_bar:
            bar.close()
    return cs


def run_tasks(tasks: Sequence[Any], settings: SearchSettings, options: dict[str, Any], execution: Execution,
              done: Callable[[ControllerEntry], None], *, start: Callable[[], None] | None = None,
              saved: Callable[[], str] | None = None) -> None:
    """Fit every task (:func:`~snnctl.search.fit_dof` with ``settings`` and ``options``) where ``execution``
    says: in this process, on the persistent local pool, or on Dask (its scheduler or client); ``done(entry)``
    gets each :class:`ControllerEntry` as it finishes, in completion order.

    ``start()`` is called once the simulator is compiled and the executor is there; ``saved()`` says what is
    kept when a worker process dies (:class:`~snnctl.errors.SearchError`). Interrupted or failed, the work
    in progress is stopped at once (the local pool is killed, Dask futures cancelled).
    """
    backend, workers, scheduler, client = execution.backend, execution.workers, execution.scheduler, execution.client
    progress, announce = execution.progress, execution.announce
    own_client = None
    if scheduler is not None and client is None:
        client = own_client = connect(scheduler, timeout=execution.scheduler_timeout)
    n_local = min(workers or cpu_count(), len(tasks))
    if client is None and backend == "reference":
        # compile here once; the workers then load it from the cache
        warm_simulator(announce=bool(progress) if announce is None else announce)
    if client is not None:
        executor = client.get_executor()
    elif n_local > 1:
        executor = _local_pool(workers or cpu_count())
    else:
        executor = None
    if start is not None:
        start()
    finished = False
    try:
        if executor is None:
            for task in tasks:
                done(_fit_one(task, settings, options))
        else:
            futures = [executor.submit(_fit_one, task, settings, options) for task in tasks]
            try:
                for fut in cf.as_completed(futures):
                    done(fut.result())
            except cf.process.BrokenProcessPool:
                raise SearchError("a worker process died" + (f"; {saved()}" if saved is not None else "")) from None
            finally:
                for f in futures:
                    f.cancel()
        finished = True
    finally:
        if client is None and executor is not None and not finished:
            shutdown_pool(kill=True)  # interrupted or failed: stop the work in progress now
        if own_client is not None:
            own_client.close()
