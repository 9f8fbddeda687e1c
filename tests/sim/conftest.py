import pytest

from snnctl.lang import PAPER_GENOMES, genome_to_word
from snnctl.network import word_to_graph


@pytest.fixture(scope="session")
def paper_graphs():
    return [word_to_graph(genome_to_word(g)) for g in PAPER_GENOMES.values()]
