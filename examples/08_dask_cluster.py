"""
Fit on a Dask cluster
=====================

Give ``fit_character`` a ``distributed.Client`` (or ``scheduler="tcp://host:8786"``) and the DOFs go to the
cluster's workers instead of local processes — the same code path. Here the cluster is a ``LocalCluster``.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from distributed import Client, LocalCluster

from snnctl.motion import load_bundled
from snnctl.search import Execution, fit_character

if __name__ == "__main__":
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        cs = fit_character(load_bundled("walk"), dofs=["RightKnee.z", "LeftKnee.z"],
                           execution=Execution(client=client, progress=False))
        for d, e in cs.entries.items():
            print(f"{d}: genome {e.genome}, ERR {e.error:.3f}")

    # each DOF's ERR and the word the cluster found for it
    fig, ax = plt.subplots(figsize=(7, 2.8))
    names = list(cs.entries)
    ax.barh(names, [cs.entries[d].error for d in names], color="tab:red", label="SNN ERR")
    ax.axvline(0.08, color="black", ls="--", lw=1, label="ε = 0.08 (search stops)")
    for k, d in enumerate(names):
        ax.text(0.002, k, f"genome {list(cs.entries[d].genome)}", va="center", fontsize=8, color="white")
    ax.set_xlabel("ERR (Eq. 5)")
    ax.set_xlim(0, 0.16)
    ax.set_title("fitted on a Dask LocalCluster (2 workers)")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
