"""Controllers of the paper's Fig. 2 words on the bundled walk, written without a search (fast)."""

from snnctl.lang import format_word, genome_to_word
from snnctl.motion import load_bundled
from snnctl.search import ControllerEntry, ControllerSet, make_task

#: Fig. 2's words (B1, B2, B3) and the static words of their shapes (fac/adapt genes off), on walk DOFs.
GENOMES = {
    "RightKnee.z": (0, 0, 0, 0, 0, 1, 1),      # B1, static
    "LeftKnee.z": (1, 0, 0, 0, 0, 15, 15),     # B2 without fac/adapt
    "RightHip.z": (1, 0, 0, 0, 0, 50, 50),     # B3 without fac/adapt
    "RightElbow.z": (1, 0, 1, 1, 0, 15, 15),   # B2: facilitation and presynaptic inhibition
    "LeftElbow.z": (1, 1, 1, 1, 1, 50, 50),    # B3
}
STATIC = ["RightKnee.z", "LeftKnee.z", "RightHip.z"]


def fig2_controllers():
    walk = load_bundled("walk")
    entries = {}
    for i, (dof, genome) in enumerate(GENOMES.items()):
        task = make_task(walk, dof)
        entries[dof] = ControllerEntry(
            dof=dof, word=format_word(genome_to_word(list(genome)), layout="line"), genome=genome, error=None,
            trigger_times=tuple(map(float, task.triggers.times)),
            trigger_values=tuple(map(float, task.triggers.values)),
            seed=i, gain=1.0 + 0.15 * i, speed=1.2 - 0.1 * i, scale=task.scale)
    return ControllerSet(entries=entries, motion="walk", duration=walk.duration)
