"""Shared settings of the validation scripts (one module, as in Brian2's ``examples/frompapers/``).

Every script in this folder imports this module for

* the clips, DOF subsets, seed and search options (ε, limit) of the paper's §4 — the full set and the
  ``--quick`` subset used by the tests;
* the output folder: ``--out DIR``, by default the git-ignored scratch folder ``validation/scratch/`` so a casual
  run never overwrites the committed record; ``make validate`` passes ``--out validation/out``;
* :func:`save_results`, which writes the figure (PNG) and the numbers (JSON) atomically, and :func:`provenance`,
  which every JSON carries: the settings (:func:`settings`), the code version (:func:`code_version`, ``git
  describe --always --dirty``) and the machine (:func:`machine_info`: platform, CPU model, cores, versions);
* :func:`controllers`, a cache of fitted controller files in ``OUT/controllers/``: a fit of walk or run done by
  one script is reused by the next within one ``run_all`` (the file name carries a hash of every setting that
  changes the fit — clip, DOFs, ε, limit, seed, model parameters, snnctl version — so a parameter change
  never reuses a stale fit).

Nothing here holds a measured number: every result is computed when a script runs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # run from a checkout without installing

import snnctl  # noqa: E402
from snnctl._io import atomic_write_text, save_figure  # noqa: E402
from snnctl.sim import DEFAULT_PARAMS  # noqa: E402

#: Where a script writes unless told otherwise (git-ignored); the committed record is ``validation/out``.
DEFAULT_OUT = HERE / "scratch"
#: The committed record that ``make validate`` writes.
RECORD_OUT = HERE / "out"

#: Algorithm 2's options of §4.7: stop below ε = 0.08 (per-sample ERR) or after 270 genomes.
EPS = 0.08
LIMIT = 270
SEED = 0
#: Worker processes for the whole-character fits (this machine has 2 cores).
WORKERS = 2

#: Clips of the figures. DeepMimic clips are 30 fps; cmu_01_01 is 120 fps motion capture.
TRAIN_CLIPS = ("walk", "run")
SIMILAR_VARIANTS = ("turn_left0", "turn_right0", "0walk_forward")
INTERPOLATION_CLIPS = ("walk", "run", "cmu_01_01")
MOCAP_CLIP = "cmu_01_01"

#: ``--quick``: a few DOFs that move in every DeepMimic clip (legs and arms), for tests.
QUICK_DEEPMIMIC_DOFS = ("RightKnee.z", "RightHip.z", "LeftShoulder.z", "RightElbow.z")

#: Hand and arm DOF groups of the CMU skeleton for Fig. 12 (the paper used a sensor glove; see README).
HAND_GROUPS = {
    "fingers": ("RightFingerBase.z", "RightFingerBase.y", "RightFingerBase.x",
                "LeftFingerBase.z", "LeftFingerBase.y", "LeftFingerBase.x",
                "RFingers.z", "LFingers.z"),
    "thumb": ("RThumb.z", "RThumb.y", "RThumb.x", "LThumb.z", "LThumb.y", "LThumb.x"),
    "wrist": ("RightHand.z", "RightHand.y", "RightHand.x", "LeftHand.z", "LeftHand.y", "LeftHand.x"),
    "elbow": ("RightForeArm.z", "RightForeArm.y", "RightForeArm.x",
              "LeftForeArm.z", "LeftForeArm.y", "LeftForeArm.x"),
}
HAND_DOFS = tuple(d for g in HAND_GROUPS.values() for d in g)
#: ``--quick`` on the CMU clip: one DOF of each hand/arm group.
QUICK_CMU_DOFS = ("RightFingerBase.z", "RThumb.y", "RightHand.x", "RightForeArm.z")

#: The paper's numbers (§4.7) that the timings are compared with.
PAPER_TRAIN_S = (40.12, 32.24)        # mean, std per joint, 1 s of motion
PAPER_INFER_MS = (273.26, 16.62)      # mean, std for 1 s of motion
PAPER_CPU = "Intel i5-1035G1, 8 cores at 1 GHz, no parallelization"


def parse_args(description, argv=None, extra=None):
    """The command line every script shares: ``--out DIR`` and ``--quick``."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help="output folder (default validation/scratch; the committed record is validation/out)")
    p.add_argument("--quick", action="store_true", help="fewer DOFs / cases (for tests)")
    p.add_argument("--workers", type=int, default=WORKERS, help="worker processes for fits (default 2)")
    if extra is not None:
        extra(p)
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    return args


def settings(args=None):
    """The settings a script ran with, for its JSON: the shared search options and every command-line option."""
    d = {"eps": EPS, "limit": LIMIT, "seed": SEED, "params": asdict(DEFAULT_PARAMS),
         "snnctl_version": snnctl.__version__, "code": _code_hash()}
    if args is not None:
        opts = {k: (_repo_relative(v) if isinstance(v, Path) else v) for k, v in sorted(vars(args).items())}
        d.update({"quick": bool(opts.get("quick", False)), "workers": opts.get("workers"), "options": opts})
    return d


def _repo_relative(path):
    """``path`` relative to the checkout when inside it (no machine-specific absolute path in a JSON)."""
    try:
        return Path(path).resolve().relative_to(HERE.parent).as_posix()
    except ValueError:
        return str(path)


def code_version():
    """``git describe --always --dirty`` of the checkout the scripts run from, or ``"unknown"`` outside one.

    Changes to the committed record (``validation/out``) do not count as dirty: ``make validate`` rewrites it while
    it runs, and a record of a clean checkout should say so.
    """
    def git(*cmd):
        return subprocess.run(["git", *cmd], cwd=HERE.parent, capture_output=True, text=True, timeout=30,
                              check=False)

    try:
        described = git("describe", "--always")
        if described.returncode != 0 or not described.stdout.strip():
            return "unknown"
        changed = git("diff", "--quiet", "HEAD", "--", ".", f":(exclude){RECORD_OUT.relative_to(HERE.parent)}")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return described.stdout.strip() + ("-dirty" if changed.returncode != 0 else "")


def provenance(args=None):
    """``{"settings", "code_version", "machine"}``: what every validation JSON records about its run."""
    return {"settings": settings(args), "code_version": code_version(), "machine": machine_info()}


def machine_info():
    """Platform, CPU model (from /proc/cpuinfo), core count and library versions."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {"python": platform.python_version(), "numpy": np.__version__, "snnctl": snnctl.__version__}
    for mod in ("brian2", "scipy", "distributed"):
        try:
            versions[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001 - a missing optional library is just not listed
            versions[mod] = None
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    return {"platform": platform.platform(), "cpu": cpu, "cores": os.cpu_count(), "load_1min": load,
            "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "versions": versions}


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def save_results(out, name, fig, data, args=None):
    """Write ``OUT/NAME.png`` (the figure) and ``OUT/NAME.json`` (the numbers and :func:`provenance`), atomically."""
    out = Path(out)
    paths = {}
    if fig is not None:
        save_figure(fig, out / f"{name}.png", dpi=110, tight=True)
        paths["png"] = f"{name}.png"
    data = dict(data)
    data.setdefault("name", name)
    for k, v in provenance(args).items():
        data.setdefault(k, v)
    atomic_write_text(out / f"{name}.json", json.dumps(_jsonable(data), indent=1) + "\n")
    paths["json"] = f"{name}.json"
    return paths


def _code_hash():
    """Hash of the code a fit depends on, so a changed model or search never reuses a stale fit."""
    h = hashlib.sha1()
    root = Path(snnctl.__file__).resolve().parent
    for sub in ("lang", "network", "sim", "motion", "search"):
        for f in sorted((root / sub).glob("*.py")):
            h.update(f.read_bytes())
    return h.hexdigest()[:12]


def _key(motion, dofs, search="paper"):
    blob = json.dumps({"code": _code_hash(), "motion": motion.name, "duration": round(motion.duration, 6), "dofs": dofs,
                       "search": search,
                       "eps": EPS, "limit": LIMIT, "seed": SEED,
                       "params": asdict(DEFAULT_PARAMS), "version": snnctl.__version__},
                      sort_keys=True)
    return hashlib.sha1(blob.encode()).hexdigest()[:10]


def controllers(motion, out, *, dofs=None, workers=WORKERS, log=print, search="paper"):
    """Fitted controllers of ``motion`` (all rotation DOFs or ``dofs``), from the cache or fitted now.

    ``search="paper"`` (the figures: the paper's claims with the paper's own search, Algorithm 2 as printed) or
    ``"refine"`` (the default search, with its own settings).

    Returns ``(ControllerSet, info)``; ``info`` says whether the fit was cached and how long it took.
    """
    from snnctl.search import Execution, SearchSettings, fit_character, load_controllers

    dofs = None if dofs is None else sorted(dofs)
    path = Path(out) / "controllers" / f"{motion.name}_{_key(motion, dofs, search)}.json"
    marker = path.with_suffix(".done")
    if marker.exists() and path.exists():
        cs = load_controllers(path)
        info = json.loads(marker.read_text())
        info["cached"] = True
        log(f"  controllers of {motion.name}: reused {path.name} ({len(cs.entries)} DOFs)")
        return cs, info
    path.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    opts = dict(eps=EPS, limit=LIMIT) if search == "paper" else {}
    cs = fit_character(motion, SearchSettings.preset(search, **opts), dofs=dofs, seed=SEED, out=path,
                       execution=Execution(workers=workers, progress=False))
    info = {"cached": False, "fit_seconds": time.perf_counter() - t0, "workers": workers,
            "n_fitted": len(cs.entries), "n_skipped": len(cs.skipped), "file": str(path.name)}
    atomic_write_text(marker, json.dumps(info))
    log(f"  controllers of {motion.name}: fitted {len(cs.entries)} DOFs in {info['fit_seconds']:.1f} s "
        f"({workers} workers) -> {path.name}")
    return cs, info


def moving_dofs(motion, dofs=None):
    """Rotation DOFs of ``motion`` that move (the ones a controller can be fitted on)."""
    from snnctl.motion.error import FLAT_RANGE
    from snnctl.search import character_dofs

    return [d for d in character_dofs(motion, dofs) if np.ptp(motion.dof(d)) > FLAT_RANGE]


def clip_dofs(name, quick):
    """The DOFs a script fits on clip ``name``: every rotation DOF (None), or the quick subset."""
    if not quick:
        return None
    return list(QUICK_CMU_DOFS) if name == MOCAP_CLIP else list(QUICK_DEEPMIMIC_DOFS)


def crop(motion, seconds):
    """The first ``seconds`` of ``motion`` (the §4.7 timings use 1 s of motion)."""
    keep = motion.times <= motion.times[0] + seconds + 1e-9
    return replace(motion, name=f"{motion.name}_{seconds:g}s", times=motion.times[keep],
                   angles=motion.angles[keep], root_positions=motion.root_positions[keep],
                   rotation_orders=None, loop=False)


def strip_tracks(report):
    """A reconstruction report without its arrays (for JSON)."""
    return {k: v for k, v in report.items() if k != "tracks"}


def long_clip(seconds, name=None):
    """A long motion-capture clip: the held-out CMU 01_01 excerpt (8 s, 120 fps) played forwards, then backwards,
    then forwards ... (no jump at the joins) up to ``seconds``; the root stays at its first position."""
    from dataclasses import replace

    from snnctl.motion import load_motion

    m = load_motion(HERE / "data" / "cmu_01_01_test.bvh")
    n = int(round(seconds * m.fps)) + 1
    parts, k = [], 0
    while sum(len(p) for p in parts) < n:
        a = m.angles if k % 2 == 0 else m.angles[::-1]
        parts.append(a if k == 0 else a[1:])
        k += 1
    return replace(m, name=name or f"cmu_01_01_pingpong_{seconds:g}s", angles=np.concatenate(parts)[:n],
                   times=np.arange(n) / m.fps, root_positions=np.repeat(m.root_positions[:1], n, axis=0),
                   joint_positions=None)
