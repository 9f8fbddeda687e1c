"""A tiny stand-in for the search layer, with the engine interface of ``snnctl.studio.engine``.

The "controller" is a first-order lag towards the target staircase whose time
constant is set by the genome's last pool size (bigger pool → faster joint).
Fitting tries the seven pool sizes and keeps the best. It is deterministic,
fast, and polls ``should_stop`` like the real search, so the studio's
behaviour (superseding, limits, sessions) can be tested without the simulator.
"""

from __future__ import annotations

import json
import threading
import time

import numpy as np

from snnctl.errors import ControllerFileError
from snnctl.lang import format_word, genome_to_word, word_to_genome
from snnctl.sim import DEFAULT_PARAMS
from snnctl.spec import ControllerSpec
from snnctl.studio import _motion
from snnctl.studio.engine import LoadedSession, Outcome

POOLS = (1, 5, 10, 15, 20, 35, 50)
fit_delay = 0.0          # seconds per tried candidate (tests raise it to provoke overlap)
started = threading.Event()


warm_ups = 0            # how often warm_up ran
last_fit = {}           # the last fit's DOF and how many candidates it tried before it ended
running = threading.Event()  # set while a fit runs


warm_delay = 0.0        # seconds the warm-up takes (tests raise it)


def warm_up(motion, params, settings=None):
    global warm_ups
    time.sleep(warm_delay)
    warm_ups += 1
    return 0


def _run(motion, dof, pool, times, values, dt):
    DT = float(dt)
    t = np.arange(0.0, motion.duration + DT / 2, DT)
    target = _motion.target_staircase(times, values, t)
    tau = 0.25 / pool ** 0.5
    a = DT / (tau + DT)
    theta = np.empty_like(target)
    x = float(motion.dof(dof)[0])
    for i, g in enumerate(target):
        x += a * (g - x)
        theta[i] = x
    ref = _motion.reference_at(motion, dof, t)
    rng = float(ref.max() - ref.min())
    err = float(np.mean(np.abs(ref - theta)) / rng) if rng > 1e-12 else None
    return t, theta, err


def _spec(settings, word, genome, seed, spec=None):
    """The outcome's controller: the given word, driven as the session drives (a made-up ease for "ease")."""
    ease = None
    if settings.drive == "ease":
        ease = spec.ease if spec is not None and spec.ease is not None else (1.0, 1.0)
    return ControllerSpec(word=word, genome=genome, seed=seed, drive=settings.drive,
                          lead=settings.lead if spec is None else spec.lead, ease=ease,
                          **({} if spec is None else dict(gain=spec.gain, speed=spec.speed, scale=spec.scale)))


def _outcome(motion, t, theta, spec, err, n, t0):
    return Outcome(spec=spec, error=err, theta=np.interp(_motion.clip_time(motion), t, theta), plot_t=t[::5],
                   plot_theta=theta[::5], n_evaluated=n, seconds=time.perf_counter() - t0, stopped="")


def fit(motion, dof, trigger_times, trigger_values, settings, *, params, seed, should_stop):
    t0 = time.perf_counter()
    running.set()
    started.set()
    try:
        return _fit(motion, dof, trigger_times, trigger_values, settings, params=params, seed=seed,
                    should_stop=should_stop, t0=t0)
    finally:
        running.clear()


def _fit(motion, dof, trigger_times, trigger_values, settings, *, params, seed, should_stop, t0):
    limit = settings.limit
    best = None
    n = 0
    stopped = "limit"
    for pool in POOLS[:limit]:
        if should_stop():
            stopped = "cancelled"
            break
        time.sleep(fit_delay)
        t, theta, err = _run(motion, dof, pool, trigger_times, trigger_values, params.dt)
        n += 1
        if best is None or (err or 0) < (best[2] or 0):
            best = (pool, (t, theta), err)
    if best is None:
        t, theta, err = _run(motion, dof, 1, trigger_times, trigger_values, params.dt)
        best = (1, (t, theta), err)
    pool, (t, theta), err = best
    genome = (0, 0, 0, 0, 0, pool, pool)
    out = _outcome(motion, t, theta, _spec(settings, format_word(genome_to_word(genome)), genome, seed), err, n, t0)
    last_fit.clear()
    last_fit.update(dof=dof, tried=n, stopped=stopped)
    return Outcome(**{**out.__dict__, "stopped": stopped})


def simulate(motion, dof, word, trigger_times, trigger_values, settings, *, params, spec=None):
    t0 = time.perf_counter()
    try:
        genome = word_to_genome(word)
    except ValueError:
        pool = min(50, max(1, int(word.plus.pool)))
        genome = (0, 0, 0, 0, 0, pool, pool)
    pool = max(1, int(genome[5]))
    t, theta, err = _run(motion, dof, pool, trigger_times, trigger_values, params.dt)
    return _outcome(motion, t, theta, _spec(settings, format_word(word), genome, 0 if spec is None else spec.seed,
                                            spec), err, 1, t0)


def simulate_keys(motion, edits, settings, *, params):
    """Each DOF's controller through its new keys (one call for all, as the real engine batches them)."""
    t0 = time.perf_counter()
    out = {}
    for dof, (spec, times, values) in edits.items():
        pool = max(1, int(spec.genome[5])) if spec.genome else 1
        t, theta, err = _run(motion, dof, pool, times, values, params.dt)
        out[dof] = Outcome(spec=spec, error=err, theta=np.interp(_motion.clip_time(motion), t, theta),
                           plot_t=t[::5], plot_theta=theta[::5], n_evaluated=1, seconds=time.perf_counter() - t0)
    return out


def session_text(motion, entries, *, params, search_name="refine", drive=None, lead=None, ease_choice=None):
    return json.dumps({"format": "fake-controllers", "motion": motion.name, "duration": motion.duration,
                       "dt": params.dt, "entries": {e["dof"]: e for e in entries}})


def save_session(path, motion, entries, *, params, search_name="refine", drive=None, lead=None, ease_choice=None):
    from snnctl._io import atomic_write_text

    atomic_write_text(path, session_text(motion, entries, params=params))


def read_session(doc, motion, *, source):
    try:
        if doc.get("format") != "fake-controllers":
            raise ControllerFileError(f"{source}: not a controller file (no 'format': 'fake-controllers')")
        same = doc["motion"] == motion.name and abs(float(doc["duration"]) - motion.duration) < 1e-6
        entries = [dict(e, trigger_times=e["trigger_times"] if same else None,
                        trigger_values=e["trigger_values"] if same else None) for e in doc["entries"].values()]
        return LoadedSession(entries=entries, params=DEFAULT_PARAMS.replace(dt=float(doc["dt"])),
                             motion=doc["motion"], duration=float(doc["duration"]), same_motion=same)
    except ControllerFileError:
        raise
    except (ValueError, KeyError, AttributeError, TypeError) as exc:
        raise ControllerFileError(f"{source}: corrupt controller file ({exc})") from None


def load_session(path, motion):
    try:
        doc = json.loads(open(path, encoding="utf-8").read())
    except ValueError as exc:
        raise ControllerFileError(f"{path}: corrupt controller file ({exc})") from None
    return read_session(doc, motion, source=str(path))
