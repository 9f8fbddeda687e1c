"""NIR consumers: the bundled walk, fitted with the default search, exported as NIR and run in snnTorch and Spyx.

For every fitted DOF: the ERR (mean |Δθ| / range) and the largest |Δθ| / range between snnctl's θ and the
θ of the exported graph run (a) by the float64 reference of the NIR semantics (:func:`simulate_nir`) as plain
NIR, (b) in snnTorch, (c) in Spyx; words with facilitation or PSI also with the extension simulated exactly.
For those words, (a) is the cost of the standard-node approximation. Writes ``nir_consumers.json`` and a
Markdown table (``nir_consumers.md``) for validation/README.md.

    python validation/nir_consumers.py --out validation/out [--quick]
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import params as P  # noqa: E402
from snnctl._io import atomic_write_text  # noqa: E402
from snnctl.export import entry_graph, entry_target  # noqa: E402
from snnctl.export.nir import controller_to_nir, nir_bytes, simulate_nir  # noqa: E402
from snnctl.export.nir_consumers import CONSUMERS, consumer_version, run_in_consumer  # noqa: E402
from snnctl.sim.reference import compile_batch, simulate  # noqa: E402


def _available():
    out = []
    for c in CONSUMERS:
        try:
            __import__(c)
            out.append(c)
        except ImportError:
            print(f"nir_consumers: {c} cannot be imported here; its column stays empty")
    return out


def main(argv=None):
    import io

    import nir

    args = P.parse_args(__doc__.splitlines()[0], argv)
    from snnctl.motion import load_bundled

    cs, info = P.controllers(load_bundled("walk"), args.out, workers=args.workers, search="refine",
                             dofs=["RightKnee.z", "LeftHip.z", "RightElbow.z", "LeftShoulder.z"] if args.quick
                             else None)
    consumers = _available()
    rows = []
    for dof in sorted(cs.entries):
        e = cs.entries[dof]
        target, theta0 = entry_target(e, cs.dt)
        g = entry_graph(e)
        params = cs.model_params()
        ref = simulate(compile_batch([g], params), target[None], theta0=theta0)["theta"][0]
        rng = float(np.ptp(target))
        G = nir.read(io.BytesIO(nir_bytes(controller_to_nir(g, params, name=dof, extensions=True,
                                                            theta_d=target, theta0=theta0))))
        dynamic = "extensions" in G.metadata["snnctl"]
        row = {"dof": dof, "word": e.word, "dynamic": dynamic, "range": rng, "steps": len(target)}

        def score(theta, key):
            d = np.abs(np.asarray(theta) - ref) / rng
            row[f"{key}_err"], row[f"{key}_max"] = float(d.mean()), float(d.max())

        score(simulate_nir(G, target, theta0=theta0)["theta"], "plain")
        if dynamic:
            score(simulate_nir(G, target, theta0=theta0, dynamic=True)["theta"], "extension")
        for c in consumers:
            t = time.perf_counter()
            score(run_in_consumer(G, target, c, theta0=theta0), c)
            row[f"{c}_seconds"] = time.perf_counter() - t
        rows.append(row)
        print(dof, "dynamic" if dynamic else "static",
              " ".join(f"{k}={v:.4f}" for k, v in row.items() if k.endswith("_err")))

    def summary(sel, key):
        v = [r[f"{key}_err"] for r in rows if sel(r) and f"{key}_err" in r]
        m = [r[f"{key}_max"] for r in rows if sel(r) and f"{key}_max" in r]
        return {"n": len(v), "mean_err": float(np.mean(v)) if v else None,
                "median_err": float(np.median(v)) if v else None, "worst_max": float(np.max(m)) if m else None}

    groups = {"static": lambda r: not r["dynamic"], "dynamic": lambda r: r["dynamic"]}
    keys = ["plain", "extension", *consumers]
    table = {g: {k: summary(sel, k) for k in keys} for g, sel in groups.items()}
    data = {"motion": "walk", "search": "refine", "fit": info, "consumers": {c: consumer_version(c)
                                                                            for c in consumers},
            "rows": rows, "summary": table, "settings": P.settings(args)}
    P.save_results(args.out, "nir_consumers", None, data, args)
    lines = ["| words | DOFs | run | ERR vs snnctl (mean) | median | worst max \\|Δθ\\|/range |",
             "|---|---|---|---|---|---|"]
    names = {"plain": "plain NIR, float64 reference", "extension": "with the extension (exact)",
             **{c: f"{c} {consumer_version(c)}" for c in consumers}}
    for gname, d in table.items():
        for k in keys:
            s = d[k]
            if s["n"]:
                lines.append(f"| {gname} | {s['n']} | {names[k]} | {s['mean_err']:.4f} | {s['median_err']:.4f} "
                             f"| {s['worst_max']:.4f} |")
    atomic_write_text(Path(args.out) / "nir_consumers.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
