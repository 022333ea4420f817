"""What a policy observes: the named layouts of the network's input, each a function of the vehicle's state
(x, y, phi) and the scenario, so a policy is still a function of the paper's state.

- ``state`` (the paper's): [(x - x_mid) / x_half, (y - y_mid) / y_half, phi / pi].
- ``zones``: the same three, then the goal and every zone seen from the vehicle: the goal's distance over
  the larger half-width of the bounds and the cosine and sine of its bearing from the heading; per zone (in
  the scenario's order) the nearness L / (L + gap) of its edge (gap = distance to the edge, floored at 0;
  L the step length: 1 at the edge, 1/2 one step away) and the cosine and sine of its centre's bearing from
  the heading. 6 + 3 x (number of zones) inputs. A network then need not learn where the zones lie from (x, y)
  alone, which matters most for starts next to a zone and for headings it has seen few of.
- ``bounds``: the ``zones`` layout, then the bounds' four sides (east, north, west, south) seen the same way:
  the nearness L / (L + gap) of each (gap = distance to the side, floored at 0) and the cosine and sine of its
  outward normal's bearing from the heading. 18 + 3 x (number of zones) inputs. A vehicle near a side,
  headed out, must turn at once and the right way; from (x, y, phi) alone a network learns that late.
- ``nearest``: everything seen from the vehicle, nothing of where it is: the goal's distance (over the larger
  half-width) and bearing; the five zones of nearest edge, nearest first (ties in the scenario's order), each
  as a mask 1, the nearness of its edge, the bearing of its centre and its radius over the larger half-width
  (fewer zones: the rest all 0); the bounds' four sides as in ``bounds``. 40 inputs whatever the number or
  order of the zones, so one network can serve layouts of any size (past five, the nearest five).

Every value is rounded to float32, as SB3 feeds it to the network. The ``zones`` layout is computed by one
compiled function (:func:`nogo.rl.kernels.observe`) for training, for batches and inside the compiled closed
loop, so all three see bit for bit the same numbers.
"""

from __future__ import annotations

import numpy as np

from nogo.errors import NogoError
from nogo.scenario import Scenario
from nogo.vehicles.step import OBSERVATION_LAYOUT, scale_observation

OBSERVATIONS = ("state", "zones", "bounds", "nearest")
"""Layouts of the network's input, by name; their position is the code the compiled loops take."""
NEAREST = 5
"""Zones the ``nearest`` layout observes: the nearest by edge; a scenario with fewer pads with zeros (mask 0),
one with more is seen through its nearest five."""
_ZONES = (OBSERVATION_LAYOUT[:-1] + ", |g - p| / max(x_half, y_half), cos and sin of (bearing of g - phi), "
          "per zone: L / (L + max(|c - p| - r, 0)), cos and sin of (bearing of c - phi)")
LAYOUTS = {
    "state": OBSERVATION_LAYOUT,
    "zones": _ZONES + "]",
    "bounds": _ZONES + ", per side of the bounds (east, north, west, south): L / (L + max(gap, 0)), cos and sin "
                       "of (bearing of its outward normal - phi)]",
    "nearest": "[|g - p| / max(x_half, y_half), cos and sin of (bearing of g - phi), per zone of the 5 of nearest "
               "edge, nearest first: 1, L / (L + max(|c - p| - r, 0)), cos and sin of (bearing of c - phi), "
               "r / max(x_half, y_half) (a missing one: 0, 0, 0, 0, 0), per side of the bounds (east, north, west, "
               "south): L / (L + max(gap, 0)), cos and sin of (bearing of its outward normal - phi)]",
}
"""What each layout holds, as saved in an agent file."""


def check_observation(name: str) -> str:
    if name not in OBSERVATIONS:
        raise NogoError(f"observation must be one of {OBSERVATIONS}, got {name!r}")
    return name


def n_observations(scenario: Scenario, name: str) -> int:
    """The length of the network's input for this layout on this scenario."""
    code = OBSERVATIONS.index(check_observation(name))
    if code == 3:
        return 3 + 5 * NEAREST + 12
    return 3 if code == 0 else 6 + 3 * len(scenario.zones) + (12 if code == 2 else 0)


def observation_params(scenario: Scenario) -> tuple:
    """The scenario's numbers the compiled observation takes: centre and half-width of the bounds (x, y), the
    goal, the zones' centres and radii, the step length."""
    (x0, x1), (y0, y1) = scenario.bounds
    centers = np.array([z.center for z in scenario.zones], dtype=float).reshape(-1, 2)
    radii = np.array([z.radius for z in scenario.zones], dtype=float)
    return ((x0 + x1) / 2, (x1 - x0) / 2, (y0 + y1) / 2, (y1 - y0) / 2, np.asarray(scenario.goal, dtype=float),
            centers, radii, float(scenario.step_length))


def observe(scenario: Scenario, positions: np.ndarray, headings: np.ndarray, name: str = "state") -> np.ndarray:
    """The network's input at states (positions (N, 2), headings (N,)) in layout ``name``: (N, n), float32."""
    if check_observation(name) == "state":
        return scale_observation(scenario, positions, headings)
    from nogo.rl.kernels import observe_batch  # numba: compiled on first use (cached on disc)

    pos = np.ascontiguousarray(np.atleast_2d(np.asarray(positions, dtype=float)))
    phi = np.ascontiguousarray(np.asarray(headings, dtype=float).reshape(len(pos)))
    return observe_batch(OBSERVATIONS.index(name), pos, phi, n_observations(scenario, name),
                         *observation_params(scenario))
