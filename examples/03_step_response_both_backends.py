"""
Step response on both backends (Fig. 3)
=======================================

The three controllers of Fig. 2 — the shortest word B1 (a proportional controller with one motor neuron per
bus), the intermediate B2 and the longest B3 — follow a 0.5 rad step. The same networks run on the batched
NumPy reference simulator and on Brian2; both give the same θ. As in the paper's Fig. 3, the longest word
comes closest to the step.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import snnctl
from _out import out_dir
from snnctl.motion.error import err_mean
from snnctl.sim import simulate

graphs = [snnctl.word_to_graph(snnctl.genome_to_word(g), seed=0) for g in snnctl.PAPER_GENOMES.values()]
step = np.r_[np.zeros(100), np.full(900, 0.5)]  # 0.5 rad from t = 0.1 s, dt = 1 ms, 1 s
t = np.arange(len(step)) * 1e-3
ref = simulate(graphs, step, backend="reference", theta0=0.0)
b2 = simulate(graphs, step, backend="brian2", theta0=0.0)
for name, a, b in zip(snnctl.PAPER_GENOMES, ref.theta, b2.theta):
    print(f"{name}: theta(1 s) = {a[-1]:.4f} rad (reference), {b[-1]:.4f} rad (Brian2), "
          f"ERR vs step {float(err_mean(step, a)):.3f}")
print("max |reference - Brian2| =", float(np.max(np.abs(ref.theta - b2.theta))))

# %%
# The figure: θ(t) of each controller, the reference simulator as a solid line and Brian2 dashed on top of
# it (the two coincide), and the step θd.

fig, ax = plt.subplots(figsize=(9, 4))
ax.plot(t, step, color="black", ls=":", lw=1.2, label="θd: 0.5 rad step")
colours = {"B1": "tab:blue", "B2": "tab:orange", "B3": "tab:green"}
for (name, genome), a, b in zip(snnctl.PAPER_GENOMES.items(), ref.theta, b2.theta):
    err = float(err_mean(step, a))
    ax.plot(t, a, color=colours[name], lw=2, label=f"{name} {list(genome)}: ERR {err:.3f}")
    ax.plot(t, b, color="white", lw=0.8, ls=(0, (3, 3)))
ax.plot([], [], color="0.4", lw=2, label="reference (solid)")
ax.plot([], [], color="0.4", lw=0.8, ls=(0, (3, 3)), label="Brian2 (white dashes on top)")
ax.set_xlabel("time (s)")
ax.set_ylabel("joint angle θ (rad)")
ax.set_xlim(0, 1)
ax.set_ylim(-0.02, 0.6)
ax.set_title("Fig. 3: step responses of the Fig. 2 controllers")
ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
fig.tight_layout()
path = out_dir() / "fig3_step_responses.png"
fig.savefig(path, dpi=100)
print("wrote", path)
