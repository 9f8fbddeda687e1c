"""Benchmark: how fast the studio answers (a retrain of one DOF of a 1-2 s clip in under a second).

Measures, through the real FastAPI app (in-process TestClient, the real search layer, the start-up warm-up):

- the wall time of ``POST /api/dofs/{dof}/retrain`` for every rotation DOF of the bundled walk (1.27 s) and for
  a few DOFs of a 2 s slice of the 120 fps CMU capture; the first retrain after start-up is reported apart,
  with the number of controllers it evaluated against the second's (the warm-up should make them equal);
- how soon a superseded retrain answers 409 after the edit that supersedes it (it stops at its next poll);
- how fast ``GET /api/state`` answers while a retrain runs (retrains run off the event loop);
- how fast oversized words are refused (900 feed-forward paths per bus, a 5000-digit pool size);
- a key moved for the whole character (``PUT /api/keys``: the pose key at one time moved in every fitted DOF, each
  DOF's controller re-simulated through its new keys, no refit) and for one DOF (``PUT /api/dofs/{dof}/triggers``),
  side by side with the engine alone (:func:`snnctl.studio.engine.simulate_keys`) and the simulator's batched run
  alone, on the bundled walk (its 28 moving DOFs, controllers fitted through 7 shared key times) and on the 4 s
  CMU capture at 120 fps (every moving DOF, one fixed mid-size word each);
- the first retrain after start against the median of the next nine (the same DOF, seeds 1-9), in fresh
  processes with the start-up warm-up and, as the baseline, without it.

Prints medians and ratios and saves JSON (``--out``, default: a scratch folder).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import params as P

KEY_TIMES = 7        # keys shared by every DOF (as keyframes are)
KEY_MOVES = 15       # key moves timed per case
RETRAINS = 10        # retrains per fresh process: the first and nine more
MID_WORD = (1, 0, 1, 1, 0, 15, 15)  # a mid-size genome (two ff paths, adaptation, 15 MN per pool)


def _client(motion):
    from fastapi.testclient import TestClient

    from snnctl.studio.app import create_app

    app = create_app(motion)
    return TestClient(app, base_url="http://127.0.0.1:8765", headers={"X-Snnctl-Token": app.state.token})


def _retrain(client, dof, **body):
    t0 = time.perf_counter()
    r = client.post(f"/api/dofs/{dof}/retrain", json=body)
    dt = time.perf_counter() - t0
    if r.status_code != 200:
        raise SystemExit(f"retrain of {dof} failed: {r.status_code} {r.text}")
    d = r.json()
    return dt, d["stopped"], d["n_evaluated"]


def _measure(motion, dofs):
    with _client(motion) as c:
        first = _retrain(c, dofs[0])
        second = _retrain(c, dofs[0])
        rows = {d: _retrain(c, d) for d in dofs}
    times = [t for t, _, _ in rows.values()]
    return {"first_after_start": {"s": first[0], "stopped": first[1], "n_evaluated": first[2]},
            "second": {"s": second[0], "stopped": second[1], "n_evaluated": second[2]},
            "median_s": statistics.median(times), "max_s": max(times), "min_s": min(times), "n": len(times),
            "per_dof": {d: {"s": t, "stopped": s, "n_evaluated": n} for d, (t, s, n) in rows.items()}}


def _supersede_and_reads(motion, dof, repeats=5):
    """Seconds from a superseding edit to the retrain's 409, and GET /api/state latency during a retrain."""
    stop_s, read_s = [], []
    with _client(motion) as c:
        _retrain(c, dof)  # warm
        for _ in range(repeats):
            det = c.get(f"/api/dofs/{dof}").json()
            out = {}
            th = threading.Thread(target=lambda o=out: o.setdefault(
                "r", c.post(f"/api/dofs/{dof}/retrain", json={"seconds": 30, "eps": 1e-9})))
            th.start()
            time.sleep(0.05)
            t0 = time.perf_counter()
            c.get("/api/state")
            read_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            c.put(f"/api/dofs/{dof}/triggers", json={"times": det["trigger_times"]})
            th.join(60)
            stop_s.append(time.perf_counter() - t0)
            if out["r"].status_code != 409:
                raise SystemExit(f"the retrain was not superseded: {out['r'].status_code}")
    return {"superseded_answer_s_median": statistics.median(stop_s), "superseded_answer_s_max": max(stop_s),
            "state_read_during_retrain_s_median": statistics.median(read_s),
            "state_read_during_retrain_s_max": max(read_s), "repeats": repeats}


def _refusals(motion):
    """Seconds to refuse the oversized inputs (a 20 k-character word with 900 ff paths per bus, a 5000-digit
    pool size) and peak RSS growth of the process meanwhile."""
    import resource

    ff = " ".join(["ff eN=>syn"] * 900)
    words = {"900_ff_paths_per_bus": f"net theta_d->theta{{bus +{{{ff} MN[1]}}bus -{{{ff} MN[1]}}}}",
             "pool_5000_digits": "net theta_d -> theta { bus + { ff eN => syn MN[" + "9" * 5000
                                 + "] } bus - { ff eN => syn MN[1] } }"}
    out = {}
    with _client(motion) as c:
        for name, text in words.items():
            rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
            t0 = time.perf_counter()
            r = c.put("/api/dofs/RightKnee.z/word", json={"text": text})
            out[name] = {"s": time.perf_counter() - t0, "status": r.status_code, "chars": len(text),
                         "peak_rss_growth_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0}
    return out


def _keyed_controllers(motion, folder, *, fit):
    """A controller file with a controller for every moving DOF of ``motion``, all through keys at the same
    ``KEY_TIMES`` times: fitted (limit 40) when ``fit``, else the fixed ``MID_WORD`` with the DOF's own unit."""
    from snnctl.lang import format_word, genome_to_word
    from snnctl.motion.clean import still_dofs
    from snnctl.search.settings import SearchSettings
    from snnctl.sim import DEFAULT_PARAMS
    from snnctl.spec import ControllerSpec
    from snnctl.studio import _motion, engine

    times = np.linspace(0.0, float(motion.times[-1] - motion.times[0]), KEY_TIMES)
    settings = SearchSettings.preset("refine", limit=40)
    still = still_dofs(motion)
    entries = []
    for dof in motion.dof_names:
        if dof in still:
            continue
        values = _motion.reference_at(motion, dof, times)
        if fit:
            out = engine.fit(motion, dof, times, values, settings, params=DEFAULT_PARAMS, seed=0,
                             should_stop=lambda: False)
            spec, error, n = out.spec, out.error, out.n_evaluated
        else:
            task = engine._task(motion, dof, times, values, DEFAULT_PARAMS, (settings.drive, settings.lead))
            spec = ControllerSpec(word=format_word(genome_to_word(MID_WORD)), genome=MID_WORD, scale=task.scale,
                                  drive=task.drive, lead=task.lead, ease=task.ease)
            error, n = 0.0, 1
        entries.append(dict(dof=dof, error=error, trigger_times=list(times), trigger_values=list(values),
                            n_evaluated=n, **spec.to_dict()))
    path = Path(folder) / f"{motion.name}.keyed.controllers.json"
    engine.save_session(path, motion, entries, params=DEFAULT_PARAMS)
    return path, [e["dof"] for e in entries]


def _key_moves(motion, *, fit):
    """Median latency of a key move: through the API for the whole character and for one DOF, and the engine
    and the simulator alone for the whole character (the baselines), all in this process, one after the other."""
    from fastapi.testclient import TestClient

    from snnctl.sim import simulate as run_batch
    from snnctl.studio import engine
    from snnctl.studio.app import create_app

    with tempfile.TemporaryDirectory() as tmp:
        path, dofs = _keyed_controllers(motion, tmp, fit=fit)
        app = create_app(motion, controllers=path, controllers_path=Path(tmp) / "edited.json", warm_up=False)
        st = app.state.studio
        c = TestClient(app, base_url="http://127.0.0.1:8765", headers={"X-Snnctl-Token": app.state.token})
        with c:
            state = c.get("/api/state").json()
            keys = {s["dof"]: (s["trigger_times"], s["trigger_values"]) for s in state["dofs"] if s["dof"] in dofs}
            k, step = KEY_TIMES // 2, 0.2 / KEY_TIMES * float(motion.duration)
            api_all, api_one, eng, kern = [], [], [], []
            for i in range(KEY_MOVES + 1):  # the first of each is the cold one: left out of the medians
                shift = step if i % 2 == 0 else 0.0
                edits = {d: {"times": [t + shift if j == k else t for j, t in enumerate(tt)], "values": vv}
                         for d, (tt, vv) in keys.items()}
                t0 = time.perf_counter()
                r = c.put("/api/keys", json={"dofs": edits, "show": dofs[0]})
                api_all.append(time.perf_counter() - t0)
                assert r.status_code == 200, r.text
                one = edits[dofs[0]]
                t0 = time.perf_counter()
                r = c.put(f"/api/dofs/{dofs[0]}/triggers", json=one)
                api_one.append(time.perf_counter() - t0)
                assert r.status_code == 200 and r.json()["theta"] is not None, r.text
                specs = {d: (st.dofs[d].spec, e["times"], e["values"]) for d, e in edits.items()}
                t0 = time.perf_counter()
                engine.simulate_keys(motion, specs, st.settings(), params=st.params)
                eng.append(time.perf_counter() - t0)
                tasks = [engine._task(motion, d, e["times"], e["values"], st.params,
                                      (st.settings().drive, st.dofs[d].spec.lead), st.dofs[d].spec.ease)
                         for d, e in edits.items()]
                keys_ = tuple((sp.word, sp.seed, sp.gain, sp.speed, sp.scale, st.params)
                              for sp in (st.dofs[d].spec for d in edits))
                batch = engine._batch(keys_)
                target = np.vstack([t.target for t in tasks])
                theta0 = np.array([t.reference[0] for t in tasks])
                t0 = time.perf_counter()
                run_batch(batch, target, theta0=theta0, params=st.params, spikes=False)
                kern.append(time.perf_counter() - t0)
    med = {name: statistics.median(v[1:]) for name, v in
           (("api_whole_character_s", api_all), ("api_one_dof_s", api_one), ("engine_whole_character_s", eng),
            ("simulator_whole_character_s", kern))}
    return {"n_dofs": len(dofs), "duration_s": float(motion.duration), "fps": float(motion.fps),
            "controllers": "fitted (limit 40)" if fit else f"fixed genome {list(MID_WORD)}", "moves": KEY_MOVES,
            **med, "first_api_whole_character_s": api_all[0],
            "api_over_engine": med["api_whole_character_s"] / med["engine_whole_character_s"],
            "engine_over_simulator": med["engine_whole_character_s"] / med["simulator_whole_character_s"]}


BROWSER_MOVES = 8    # key moves timed in the page per case
CHROMIUM = Path("/usr/bin/chromium")


def _browser_key_moves(motion):
    """In headless Chromium (Debian's), the page's own measure of a key move (performance.now() from the edit):
    to the answer, to the frame showing the new curve, to the frame showing character B's new pose; for one DOF
    and for the whole character. ``None`` (and a note) when Chromium or playwright is missing."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return {"skipped": "playwright (python) is not installed"}
    if not CHROMIUM.exists():
        return {"skipped": f"{CHROMIUM} is missing"}
    import socket

    import uvicorn

    from snnctl.studio.app import create_app

    with tempfile.TemporaryDirectory() as tmp:
        path, dofs = _keyed_controllers(motion, tmp, fit=True)
        app = create_app(motion, controllers=path, controllers_path=Path(tmp) / "edited.json")
        with socket.socket() as sk:
            sk.bind(("127.0.0.1", 0))
            port = sk.getsockname()[1]
        srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
        th = threading.Thread(target=srv.run, daemon=True)
        th.start()
        while not srv.started:
            time.sleep(0.05)
        runs: dict = {"one_dof": [], "whole_character": []}
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=str(CHROMIUM), args=["--no-sandbox", "--disable-gpu"])
                page = browser.new_page(viewport={"width": 1400, "height": 850})
                page.goto(f"http://127.0.0.1:{port}/#token={app.state.token}")
                page.wait_for_selector('body[data-ready="1"]', timeout=60_000)
                page.wait_for_selector('#engine-note[data-state="ready"]', timeout=300_000)
                page.click("#play")  # paused, as while editing
                page.click('#joint-tree .joint[data-joint="LeftKnee"]')
                page.wait_for_function("() => window.studio.detail && window.studio.detail.dof === 'LeftKnee.z'")
                for case, k, all_dofs in (("one_dof", 4, False), ("whole_character", 3, True)):
                    page.set_checked("#keys-all", all_dofs)
                    for i in range(BROWSER_MOVES + 1):
                        d = page.evaluate("() => window.studio.detail")
                        t, v = d["trigger_times"][k], d["trigger_values"][k]
                        a = page.evaluate(f"() => window.studio.plot.clientPoint({t}, {v})")
                        dt = 0.03 if i % 2 == 0 else -0.03
                        b = page.evaluate(f"() => window.studio.plot.clientPoint({t + dt}, {v})")
                        rev = page.evaluate("() => window.studio.revision")
                        page.mouse.move(a["x"], a["y"])
                        page.mouse.down()
                        page.mouse.move(b["x"], b["y"], steps=4)
                        page.mouse.up()
                        page.wait_for_function("() => window.studio.lastKeyMove && "
                                               f"window.studio.lastKeyMove.revision > {rev}", timeout=30_000)
                        runs[case].append(page.evaluate("() => window.studio.lastKeyMove"))
                browser.close()
        finally:
            srv.should_exit = True
            th.join(10)
    out = {"viewport": [1400, 850], "renderer": "headless Chromium, --disable-gpu (software WebGL)",
           "moves": BROWSER_MOVES}
    for case, rs in runs.items():
        rs = rs[1:]  # the first move of each case is left out of the medians
        out[case] = {"n_dofs": rs[0]["n_dofs"],
                     **{f"{key}_median": statistics.median(r[key] for r in rs)
                        for key in ("answer_ms", "curve_ms", "ms", "server_ms")}}
    return out


_RETRAINS_SCRIPT = """
import json, sys, time
from fastapi.testclient import TestClient
from snnctl.studio.app import create_app
app = create_app(warm_up={warm})
with TestClient(app, base_url="http://127.0.0.1:8765", headers={{"X-Snnctl-Token": app.state.token}}) as c:
    if {warm}:
        app.state.studio.warm.wait(600)  # the user waits for "engine ready"; the retrain budget starts after it
    out = []
    for seed in range({n}):
        t0 = time.perf_counter()
        r = c.post("/api/dofs/{dof}/retrain", json={{"seed": seed, "seconds": 30}}).json()
        out.append((time.perf_counter() - t0, r["n_evaluated"], r["stopped"]))
    print(json.dumps({{"retrains": out, "warm_note": app.state.studio.warm_note}}))
"""


def _first_vs_median(dof="RightKnee.z"):
    """First retrain after start against the median of the next ones, in fresh processes, with and without the
    warm-up (the numba cache on disk is the machine's own: a warm-up loads it, as a start on that machine does)."""
    res = {}
    for warm in (True, False):
        script = _RETRAINS_SCRIPT.format(warm=warm, n=RETRAINS, dof=dof)
        env = {**os.environ, "PYTHONPATH": str(P.HERE.parent) + os.pathsep + os.environ.get("PYTHONPATH", "")}
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=900, env=env)
        if out.returncode != 0:
            raise SystemExit(f"the retrain process failed: {out.stderr[-2000:]}")
        got = json.loads(out.stdout.strip().splitlines()[-1])
        runs = got["retrains"]
        first, rest = runs[0][0], [t for t, _, _ in runs[1:]]
        res["with_warm_up" if warm else "without_warm_up"] = {
            "first_s": first, "median_rest_s": statistics.median(rest), "ratio": first / statistics.median(rest),
            "n_evaluated": [n for _, n, _ in runs], "stopped": [s for _, _, s in runs], "warm_note": got["warm_note"]}
    return {"dof": dof, "retrains": RETRAINS, **res}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=P.DEFAULT_OUT, help="output folder (default validation/scratch)")
    args = ap.parse_args(argv)
    from snnctl.motion import load_bundled
    from snnctl.search import character_dofs

    walk = load_bundled("walk")
    dofs = [d for d in character_dofs(walk) if not d.startswith("Neck.")]
    cmu = load_bundled("cmu_01_01")
    n = int(2.0 * cmu.fps) + 1
    cmu = replace(cmu, angles=cmu.angles[:n], times=cmu.times[:n], root_positions=cmu.root_positions[:n])
    res = {"walk_1.27s": _measure(walk, dofs),
           "cmu_2s_120fps": _measure(cmu, ["RightLeg.z", "LeftUpLeg.x", "RightArm.z", "RightForeArm.z"]),
           "walk_concurrency": _supersede_and_reads(walk, "RightKnee.z"),
           "refusals": _refusals(walk),
           "key_move_walk": _key_moves(walk, fit=True),
           "key_move_cmu_4s_120fps": _key_moves(load_bundled("cmu_01_01"), fit=False),
           "key_move_in_browser_walk": _browser_key_moves(walk),
           "first_vs_median_retrain": _first_vs_median()}
    print(f"{'clip':<16} {'n':>3} {'median s':>9} {'max s':>7} {'1st s':>6} {'1st/2nd evaluated':>18}  target: < 1 s")
    for k in ("walk_1.27s", "cmu_2s_120fps"):
        r = res[k]
        f, s = r["first_after_start"], r["second"]
        print(f"{k:<16} {r['n']:>3} {r['median_s']:9.3f} {r['max_s']:7.3f} {f['s']:6.3f} "
              f"{f['n_evaluated']:>8}/{s['n_evaluated']:<9}  {'reached' if r['max_s'] < 1 else 'NOT reached'}")
    cc = res["walk_concurrency"]
    print(f"superseded retrain answers 409 in {cc['superseded_answer_s_median']:.3f} s (max "
          f"{cc['superseded_answer_s_max']:.3f}); GET /api/state during a retrain "
          f"{cc['state_read_during_retrain_s_median']:.3f} s "
          f"(max {cc['state_read_during_retrain_s_max']:.3f})")
    for name, r in res["refusals"].items():
        print(f"refused {name} ({r['chars']} chars) with {r['status']} in {r['s']:.3f} s, "
              f"peak RSS +{r['peak_rss_growth_kb'] / 1024:.1f} MB")
    print(f"{'key move':<24} {'DOFs':>4} {'API whole':>10} {'API one':>8} {'engine':>8} {'simulator':>9} "
          f"{'API/engine':>10} {'engine/sim':>10}  (medians of {KEY_MOVES}, ms)")
    for k in ("key_move_walk", "key_move_cmu_4s_120fps"):
        r = res[k]
        print(f"{k:<24} {r['n_dofs']:>4} {r['api_whole_character_s'] * 1e3:10.1f} {r['api_one_dof_s'] * 1e3:8.1f} "
              f"{r['engine_whole_character_s'] * 1e3:8.1f} {r['simulator_whole_character_s'] * 1e3:9.1f} "
              f"{r['api_over_engine']:10.2f} {r['engine_over_simulator']:10.2f}")
    br = res["key_move_in_browser_walk"]
    if "skipped" in br:
        print(f"key move in the browser: NOT measured ({br['skipped']})")
    for case in ("one_dof", "whole_character"):
        if case in br:
            r = br[case]
            print(f"key move in the browser, {case.replace('_', ' ')} ({r['n_dofs']} DOFs): answer "
                  f"{r['answer_ms_median']:.0f} ms (engine {r['server_ms_median']:.0f} ms), new curve on screen "
                  f"{r['curve_ms_median']:.0f} ms, character B's pose {r['ms_median']:.0f} ms (medians of "
                  f"{br['moves']}); target: curve <= 100 ms "
                  f"{'reached' if r['curve_ms_median'] <= 100 else 'NOT reached'}")
    fm = res["first_vs_median_retrain"]
    for k in ("with_warm_up", "without_warm_up"):
        r = fm[k]
        print(f"retrain of {fm['dof']} {k.replace('_', ' ')}: first {r['first_s']:.3f} s, median of the next "
              f"{fm['retrains'] - 1} {r['median_rest_s']:.3f} s, ratio {r['ratio']:.2f}  target: <= 1.5 "
              f"{'reached' if r['ratio'] <= 1.5 else 'NOT reached'}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    P.save_results(out, "bench_studio", None, res, args)
    print("wrote", out / "bench_studio.json", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
