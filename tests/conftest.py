import pytest

from aether_fdm.scenario import load_scenario


@pytest.fixture(scope="session")
def seed():
    return load_scenario("seed")
