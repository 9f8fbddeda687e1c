"""Fitting a whole character: one controller per DOF, DOFs in parallel.

The DOFs go to a :class:`concurrent.futures.Executor`: worker processes on this machine by default, or a
Dask cluster — a ``dask.distributed`` scheduler address or Client — through the Client's
``concurrent.futures`` executor. Both run the same code path: submit one :func:`_fit_one` per DOF, collect
results as they finish, and write the controller file after each (atomically), so an interrupted fit
(Ctrl-C, a killed worker) loses no finished DOF and resumes from the file.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from dataclasses import asdict, replace
from pathlib import Path

from snnctl.errors import MotionError, SchedulerError, SearchError
from snnctl.search.astar import fit_dof, search_settings
from snnctl.search.controllers import ControllerEntry, ControllerSet, load_controllers, save_controllers
from snnctl.motion.error import SEARCH_ERROR as track_error
from snnctl.search.task import make_task
from snnctl.sim import ABSOLUTE_PARAMS, DEFAULT_PARAMS

__all__ = ["fit_character", "connect", "character_dofs"]


def character_dofs(motion, dofs=None):
    """The DOFs to fit: all of the motion's (rotation) DOFs, or the chosen ones, checked."""
    if dofs is None:
        return list(motion.dof_names)
    return [motion.dof_names[motion.dof_index(d)] for d in dofs]


def _fit_one(task, options):
    r = fit_dof(task, **options)
    # the file's error is always the per-sample ERR, whatever objective ranked the genomes
    err = r.error if options.get("error") is None else float(track_error(task.reference, r.theta))
    return ControllerEntry(dof=task.dof, word=r.word, genome=r.genome, error=err,
                           trigger_times=tuple(map(float, task.triggers.times)),
                           trigger_values=tuple(map(float, task.triggers.values)),
                           seed=r.seed, n_evaluated=r.n_evaluated, gain=r.gain, speed=r.speed, scale=r.scale)


def connect(scheduler, *, timeout=10.0):
    """A ``dask.distributed.Client`` for ``scheduler`` (an address), or :class:`SchedulerError` in time."""
    from distributed import Client

    try:
        return Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerError(f"cannot reach the Dask scheduler at {scheduler!r} within {timeout:g} s ({exc}); "
                             "check the address (e.g. tcp://127.0.0.1:8786) and that the scheduler runs") from None


def _check_resumable(out, cs, wanted):
    """Refuse to resume a controller file fitted with other settings (its DOFs would not match the new ones)."""
    have = dict(dt=cs.dt, backend=cs.backend, params=cs.params, search=cs.search,
                seed=next((e.seed for e in cs.entries.values()), wanted["seed"]))
    diff = [k for k in wanted if have[k] != wanted[k]]
    if diff:
        detail = "; ".join(f"{k}: file {have[k]!r}, now {wanted[k]!r}" for k in diff if k != "params")
        if "params" in diff:
            changed = [k for k in wanted["params"] if cs.params.get(k) != wanted["params"][k]]
            detail = "; ".join(filter(None, [detail, "model parameters: " + ", ".join(changed)]))
        raise SearchError(f"{out} was fitted with other settings ({detail}); resuming would mix controllers of "
                          "both: choose another output file, or delete it to start again")


def _new_set(motion, backend, params, settings):
    return ControllerSet(entries={}, motion=motion.name, duration=float(motion.duration), dt=params.dt,
                         params=asdict(params), backend=backend, search=dict(settings))


def fit_character(motion, *, dofs=None, backend="reference", workers=None, scheduler=None, client=None,
                  search="refine", eps=None, limit=None, neighbourhood=None, tune=None, seed=0, params=None,
                  out=None, progress=True, trigger_mode="auto", scheduler_timeout=10.0, error=None):
    """Fit one controller per DOF of ``motion``.

    Parameters
    ----------
    motion : snnctl.motion.Motion
    dofs : list of str, optional
        DOFs to fit (default: every rotation DOF).
    workers : int, optional
        Worker processes on this machine (default: the number of CPUs; 1 fits in this process).
    scheduler : str, optional
        Address of a Dask scheduler; ``client``: a ``distributed.Client``. Either one sends the DOFs to Dask.
    out : path, optional
        Controller file, written after each finished DOF; if it exists and holds controllers fitted on the
        same motion, its finished DOFs are kept (resume).
    scheduler_timeout : float
        Seconds to wait for the scheduler before :class:`SchedulerError`.
    trigger_mode : {"auto", "exact", "robust"}
        Trigger detector per DOF (see :func:`snnctl.search.task.make_task`).
    progress : bool
        Show a progress bar (DOFs done, best error so far, time left) on standard error.
    error : callable, optional
        The search's objective (see :func:`fit_dof`; picklable, e.g.
        :class:`snnctl.motion.realism.PositionVelocityError`); its repr is stored in the file's search settings.

    Returns
    -------
    ControllerSet
    """
    settings = search_settings(search, eps=eps, limit=limit, neighbourhood=neighbourhood, tune=tune)
    settings["search"] = search
    if error is not None:
        settings["error"] = repr(error)
    if params is None:
        params = ABSOLUTE_PARAMS if settings["units"] == "absolute" else DEFAULT_PARAMS
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SearchError(f"workers = {workers!r}; allowed: a whole number >= 1")
    names = character_dofs(motion, dofs)
    objective = {} if error is None else {"error": repr(error)}
    cs = None
    if out is not None and Path(out).exists():
        cs = load_controllers(out)
        if cs.motion != motion.name or abs(cs.duration - motion.duration) > 1e-6:
            raise SearchError(f"{out} holds controllers of motion {cs.motion!r} ({cs.duration:g} s), not of "
                              f"{motion.name!r} ({motion.duration:g} s); choose another output file")
        _check_resumable(out, cs, dict(dt=params.dt, backend=backend, params=asdict(params), search=settings,
                                       seed=seed))
    if cs is None:
        cs = _new_set(motion, backend, params, settings)
    tasks = []
    for d in names:
        if d in cs.entries or d in cs.skipped:
            continue
        try:
            tasks.append(make_task(motion, d, params=params, trigger_mode=trigger_mode))
        except MotionError as exc:
            cs = cs.with_skipped(d, str(exc))
    options = dict(search=search, backend=backend, eps=settings["eps"], limit=settings["limit"],
                   neighbourhood=settings["neighbourhood"], tune=settings["tune"], seed=seed, params=params,
                   error=error)
    if out is not None:
        save_controllers(out, cs)
    if not tasks:
        return cs

    own_client = None
    if scheduler is not None and client is None:
        client = own_client = connect(scheduler, timeout=scheduler_timeout)
    if client is not None:
        executor = client.get_executor()
    elif (workers or os.cpu_count() or 1) > 1 and len(tasks) > 1:
        import multiprocessing

        executor = cf.ProcessPoolExecutor(max_workers=min(workers or os.cpu_count() or 1, len(tasks)),
                                          mp_context=multiprocessing.get_context("spawn"))
    else:
        executor = None

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(names), initial=len(names) - len(tasks), unit="DOF", desc=f"fit {motion.name}",
                   dynamic_ncols=True)
    best = min((e.error for e in cs.entries.values() if e.error is not None), default=None)

    def done(entry):
        nonlocal cs, best
        cs = cs.with_entry(entry)
        best = entry.error if best is None else min(best, entry.error)
        if out is not None:
            save_controllers(out, cs)
        if bar is not None:
            bar.set_postfix_str(f"best ERR {best:.3f}, last {entry.dof} {entry.error:.3f}")
            bar.update(1)

    try:
        if executor is None:
            for task in tasks:
                done(_fit_one(task, options))
        else:
            futures = [executor.submit(_fit_one, task, options) for task in tasks]
            try:
                for fut in cf.as_completed(futures):
                    done(fut.result())
            except cf.process.BrokenProcessPool:
                raise SearchError(
                    f"a worker process died; {len(cs.entries)} DOFs are saved"
                    + (f" in {out}: run the same command again to resume" if out else "")) from None
            finally:
                for f in futures:
                    f.cancel()
    finally:
        if executor is not None and client is None:
            executor.shutdown(wait=False, cancel_futures=True)
        if own_client is not None:
            own_client.close()
        if bar is not None:
            bar.close()
    return cs
