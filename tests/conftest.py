import pytest

from aether_fdm.io.scenario import load_scenario


@pytest.fixture(scope="session")
def seed():
    return load_scenario("seed")
