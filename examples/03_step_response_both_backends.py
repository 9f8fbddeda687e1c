"""
Step response on both backends
==============================

The same network runs on the batched NumPy reference simulator and on Brian2; both give the same θ (Fig. 3).
"""

import numpy as np

import snnctl
from snnctl.sim import simulate

graphs = [snnctl.word_to_graph(snnctl.genome_to_word(g), seed=0) for g in snnctl.PAPER_GENOMES.values()]
step = np.r_[np.zeros(50), np.full(450, 0.5)]  # 0.5 rad from t = 50 ms, dt = 1 ms
ref = simulate(graphs, step, backend="reference", theta0=0.0)
b2 = simulate(graphs, step, backend="brian2", theta0=0.0)
for name, a, b in zip(snnctl.PAPER_GENOMES, ref.theta, b2.theta):
    print(f"{name}: theta(0.5 s) = {a[-1]:.4f} rad (reference), {b[-1]:.4f} rad (Brian2)")
print("max |reference - Brian2| =", float(np.max(np.abs(ref.theta - b2.theta))))
