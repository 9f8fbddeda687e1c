import numpy as np
import pytest

from snnctl.sim._fixtures import genome_graph


@pytest.fixture(scope="session")
def paper_graphs():
    from snnctl.sim._fixtures import PAPER_GENOMES

    return [genome_graph(g) for g in PAPER_GENOMES]


def step_input(n, amp, t0=100):
    x = np.zeros(n)
    x[t0:] = amp
    return x
