"""Fixtures for element tests: build a group directly and check its tangents, with the
helpers third parties use (`fem.testing`)."""

import numpy as np
import pytest

from fem import testing


def build_group(type_name, coords, params, ndm, tags=None):
    """A group of `type_name` with one element per entry of `coords` (n, 2, ndm) / `params`."""
    return testing.make_group(type_name, coords, params, ndm, tags=tags)


@pytest.fixture
def rng():
    return np.random.default_rng(20240613)


@pytest.fixture
def build():
    return build_group


@pytest.fixture
def check_tangents():
    return testing.assert_tangents
