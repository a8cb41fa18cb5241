"""Shared fixtures: the real datasets (skipped locally when absent, a failure under CI),
the synthetic dataset (written at test time, so it runs everywhere), and two small
adapters to the detectors' calling conventions.

Under CI (the environment variable ``CI`` set to ``true``, ``1`` or ``yes``, as CI
services set it) a dataset test whose data cannot be found fails, naming the dataset and
``OSPACE_DATA``: a CI run must not pass by skipping the tests that matter. Elsewhere it
is skipped, so the suite runs on a machine without the data.
"""

import os

import numpy as np
import pytest

from ospace_lib.datasets import DatasetError, find_dataset, load_dataset

from ospace_lib.validation import UnitsWarning
from synthetic import write_synthetic


def pytest_configure(config):
    # the notebooks run under strict nbval, where a stray warning fails them: here too, a
    # UnitsWarning no test asked for (with pytest.warns) is an error
    config.addinivalue_line("filterwarnings", f"error::{UnitsWarning.__module__}.{UnitsWarning.__name__}")


def under_ci(environ=None) -> bool:
    """Whether the tests run under CI (``CI`` is ``true``, ``1`` or ``yes``, any case)."""
    env = os.environ if environ is None else environ
    return env.get("CI", "").strip().lower() in ("true", "1", "yes")


def require_dataset(name):
    """The folder of dataset ``name``; skips the test when it is absent, fails it under CI.

    Parameters
    ----------
    name : str
        A name :func:`ospace_lib.datasets.find_dataset` knows (``"CocktailParty"``, ...).

    Returns
    -------
    Path
    """
    try:
        return find_dataset(name)
    except DatasetError as e:
        why = (f"{e}; or set OSPACE_DATA (now {os.environ.get('OSPACE_DATA', '')!r}) to the folder "
               f"that holds gcff/ and dsutils/")
        if under_ci():
            pytest.fail(f"under CI (CI={os.environ['CI']!r}) a missing dataset is a failure, not a skip: {why}",
                        pytrace=False)
        pytest.skip(why)


def _load_or_skip(name):
    """:func:`load_dataset` of ``name`` after :func:`require_dataset` (skip, or fail under CI)."""
    require_dataset(name)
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


# ------------------------------------------------------------------------- synthetic data


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory):
    """The synthetic dataset (:mod:`synthetic`) written once a session, both formats."""
    return write_synthetic(tmp_path_factory.mktemp("synthetic"), seed=0)


# ------------------------------------------------------------------------------- adapters
# The detector API is being reworked: these two functions are the only places the tests
# on synthetic data call it, so a change of convention is a change here.


def pretrained_detector():
    """The committed detector put forward (the pair-affinity one)."""
    import ospace_lib

    load = getattr(ospace_lib, "pretrained", None)
    if callable(load):
        return load("affinity")
    return ospace_lib.GroupDetector.pretrained()


def detect_groups(detector, xy, yaw) -> list[tuple[int, ...]]:
    """``detector.predict(xy, yaw)``'s groups as sorted tuples of person indices (rows of ``xy``)."""
    out = detector.predict(xy, yaw)
    groups = out.groups if hasattr(out, "groups") else out["groups"]
    return sorted(tuple(sorted(int(p) for p in g)) for g in groups)


def gcff_labels(model, xy, yaw) -> np.ndarray:
    """GCFF's partition of one frame: a label a person (``partition``, or the older ``predict_frame``)."""
    return (getattr(model, "partition", None) or model.predict_frame)(xy, yaw)


def gcff_groups(model, frames) -> list[list[tuple[int, ...]]]:
    """Each frame's GCFF groups as sorted tuples of ids (``predict_frames``, or the older
    batch ``predict(frames)``)."""
    batch = getattr(model, "predict_frames", None) or model.predict
    return [sorted(tuple(sorted(int(m) for m in g)) for g in groups) for groups in batch(list(frames))]
