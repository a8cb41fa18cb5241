import numpy as np
import pytest

from ospace_lib.datasets import DatasetError, find_dataset, load_dataset


def _load_or_skip(name):
    try:
        find_dataset(name)
    except DatasetError as e:
        pytest.skip(f"dataset not available: {e}")
    return load_dataset(name)


@pytest.fixture(scope="session")
def cocktail():
    return _load_or_skip("CocktailParty")


@pytest.fixture(scope="session")
def load_named():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = _load_or_skip(name)
        return cache[name]

    return get


@pytest.fixture
def rng():
    return np.random.default_rng(0)
