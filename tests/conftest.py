import pytest

from nogo.scenario import Scenario, Zone


@pytest.fixture
def paper() -> Scenario:
    return Scenario()


def two_zone_row() -> Scenario:
    """Two zones of radius 100 on the x axis between start and goal: the answer is known in closed form."""
    return Scenario(name="row", start=(-1000.0, 0.0), goal=(1000.0, 0.0),
                    bounds=((-1200.0, 1200.0), (-1200.0, 1200.0)),
                    zones=(Zone((-300.0, 0.0), 100.0), Zone((300.0, 0.0), 100.0)))
