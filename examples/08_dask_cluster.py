"""
Fit on a Dask cluster
=====================

Give ``fit_character`` a ``distributed.Client`` (or ``scheduler="tcp://host:8786"``) and the DOFs go to the
cluster's workers instead of local processes — the same code path. Here the cluster is a ``LocalCluster``.
"""

from distributed import Client, LocalCluster

from snnctl.motion import load_bundled
from snnctl.search import fit_character

if __name__ == "__main__":
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        cs = fit_character(load_bundled("walk"), dofs=["RightKnee.z", "LeftKnee.z"], client=client, progress=False)
        for d, e in cs.entries.items():
            print(f"{d}: genome {e.genome}, ERR {e.error:.3f}")
