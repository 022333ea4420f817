import math
import signal

import numpy as np
import pytest

from nogo.planners.ps.config import PSConfig
from nogo.scenario import Scenario, Zone, point_is_free, with_start_unchecked

BELOW_OPTIMUM = PSConfig().tol
"""How far below the exact optimum a PS path may end (relative): by the solver's tolerance on the scaled
constraints, within which its end point may fall short of the goal. Shorter by more is a bug."""


@pytest.fixture
def paper() -> Scenario:
    return Scenario()


def two_zone_row() -> Scenario:
    """Two zones of radius 100 on the x axis between start and goal: the answer is known in closed form."""
    return Scenario(name="row", start=(-1000.0, 0.0), goal=(1000.0, 0.0),
                    bounds=((-1200.0, 1200.0), (-1200.0, 1200.0)),
                    zones=(Zone((-300.0, 0.0), 100.0), Zone((300.0, 0.0), 100.0)))


def random_free_poses(scenario: Scenario, seed: int, n: int, half_width: float):
    """``n`` starting poses drawn uniformly (position in the square of half-width ``half_width`` about the
    origin, outside every zone; then a heading in [-pi, pi)): (position, heading, the scenario started there)."""
    rng = np.random.default_rng(seed)
    found = 0
    while found < n:
        p = rng.uniform(-half_width, half_width, 2)
        if not point_is_free(scenario, tuple(p)):
            continue
        h = float(rng.uniform(-math.pi, math.pi))
        yield p, h, with_start_unchecked(scenario, p, h)
        found += 1


def interrupt_training_at(monkeypatch, env_steps: int) -> None:
    """Make every training run raise KeyboardInterrupt (as Ctrl-C does) once it has taken ``env_steps``."""
    from nogo.rl import train as train_module

    class Interrupt(train_module.BaseCallback):
        def _on_step(self):
            if self.num_timesteps >= env_steps:
                raise KeyboardInterrupt
            return True

    original = train_module.CallbackList
    monkeypatch.setattr(train_module, "CallbackList", lambda cbs: original([*list(cbs), Interrupt()]))


def densely_clear(scenario, points, times, n=40) -> bool:
    """The path sampled n times a segment, each sample against every zone where it is at that time."""
    s = np.linspace(0.0, 1.0, n)
    p = points[:-1, None] + s[None, :, None] * (points[1:] - points[:-1])[:, None]
    t = times[:-1, None] + s[None] * (times[1:] - times[:-1])[:, None]
    for z in scenario.zones:
        c = np.asarray(z.center) + t[..., None] * np.asarray(z.velocity)
        inside = (np.linalg.norm(p - c, axis=-1) < z.radius - 1e-6) & (t >= z.appears_at)
        if inside.any():
            return False
    return True


def default_signals() -> None:
    """A job started in the background inherits SIGINT ignored (so would Python): give the child the default,
    as a terminal's foreground job has (a subprocess's ``preexec_fn``)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
