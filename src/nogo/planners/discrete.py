"""The step vehicle's own reference (``method="vehicle"``): from each start and heading, is the goal's
neighbourhood reachable at all, and in how few steps, each answer with a certificate.

The derivation: the docs site, `derivations/step-reference.md`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from nogo.checks import check_whole
from nogo.errors import NogoError
from nogo.geometry import ZONE_TOLERANCE, segment_point_closest, segment_point_distance
from nogo.planners.base import ConfiguredPlanner
from nogo.planners.dubins import turn_limited_route
from nogo.planners.exact import exact_lengths, exact_lengths_to_neighbourhood
from nogo.planners.pursuit import PursuitPlanner
from nogo.planners.wrap import WINDOWS, wrap_refutes
from nogo.result import EVENTS, Plan, judge_path
from nogo.scenario import Scenario, Zone, check_steps, replace_unchecked, with_start_unchecked
from nogo.shortest.goal_graph import closed_form
from nogo.shortest.visibility import PLANE, cutting_bounds, in_box
from nogo.vehicle import initial_heading, initial_headings, step_vehicle

CLASSES = ("feasible", "infeasible", "unknown")
PROOFS = {"unreachable": "no clear path reaches the neighbourhood at all",
          "steps": "it needs more steps than allowed",
          "reachable_set": "every turn sequence fails"}
"""The kinds of infeasibility proof (``details["proof"]``), with what each shows."""
ROUNDING = 1e-9
"""Added to rho each step, relative to the coordinates: covers the float rounding of the trajectories."""
REACHED = EVENTS.index("reached")


@dataclass(frozen=True)
class VehicleConfig:
    """Options of the step vehicle's reference."""

    steps: int | None = None
    """Longest path looked for, steps; None: the scenario's ``max_steps``."""
    splits: tuple[int, ...] = (4, 8, 16, 32)
    """Pieces each step's turn range is split into, tried coarse to fine until a proof closes. The finest
    round goes least deep before its box cap stops it, but its boxes are narrowest there, which is what
    closes some bounds: 32 proved 3 of the grid's step counts that 4-16 left open."""
    max_depth: int = 12
    """Steps the infeasibility proof looks ahead."""
    max_nodes: int = 300_000
    """Largest number of boxes the search for fewer steps keeps at one depth; past it that round stops."""
    proof_nodes: int = 1_000_000
    """Largest number of boxes the infeasibility proof keeps at one depth, where it runs again after
    ``max_nodes`` left the answer unknown (it runs only where no path turned up); past it the proof stops and
    the answer stays unknown. More boxes close more of the tight starts beside the bounds: a random layout's
    start heading out of a corner with 17-degree turns, 16 of the paper grid's 20 (start, heading) pairs
    that the 16-heading map left undecided (28.8 s for the 20 against 25.2 s)."""
    max_work: int = 300_000
    """Most boxes one round of the search for fewer steps (one entry of ``splits``) may examine; its rounds
    together are bounded by this times their number. The infeasibility proof is bounded by ``max_depth`` and
    ``proof_nodes`` alone."""
    wrap_work: int = 10_000_000
    """Most boxes the wrap bound (:mod:`nogo.planners.wrap`) may examine for a start whose step count the
    search left one or more above its bound, all its windows together (about 10 microseconds each; the paper
    grid's hardest proof, (360, 460) with 4 links, took 2.1 million, 20 s); 0: not tried."""
    wrap_windows: tuple[int, ...] = WINDOWS
    """Links in the wrap bound's windows, tried in turn until one proves (each alone, then with the path's
    first link where the start heading keeps it off the free path): each more proves more (4 links prove
    (360, 460) and (40, 320) on the paper grid, which 3 cannot) but costs more boxes (give ``wrap_work``
    enough for windows of 5 or more)."""
    tries: int = 8
    """Local optimisations of the turns (SLSQP, from the path found and perturbations of it) tried for each
    step fewer than the path found, before the search over boxes; 0: none."""
    classes_only: bool = False
    """Decide the class only (feasible with the first path found, infeasible with its proof, unknown): no
    search for fewer steps. The step count is then an upper bound, proven optimal only where it meets the
    lower bound. Much faster from headings far from the exact path's, where the bound is loose."""

    def __post_init__(self) -> None:
        check_steps(self.steps)
        for name, high in (("splits", None), ("wrap_windows", 9)):
            values = getattr(self, name)
            if not isinstance(values, (tuple, list)) or not values:
                raise NogoError(f"{name} must name at least one whole number, got {values!r}")
            for k in values:
                check_whole(name, k, high=high)
        for name in ("max_depth", "max_nodes", "proof_nodes", "max_work"):
            check_whole(name, getattr(self, name))
        check_whole("wrap_work", self.wrap_work, low=0)
        check_whole("tries", self.tries, low=0)
        if not isinstance(self.classes_only, bool):
            raise NogoError(f"classes_only must be True or False, got {self.classes_only!r}")


class VehiclePlanner(ConfiguredPlanner, config=VehicleConfig, method="vehicle", rollout=True):
    """Feasibility class, fewest steps and its proven lower bound, with the certificate path."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        headings = initial_headings(scenario, starts) if headings is None else np.asarray(headings, dtype=float)
        n_steps = self.config.steps or scenario.max_steps
        paths = PursuitPlanner(steps=n_steps).plan_many(scenario, starts, headings)
        lower = steps_lower_bound(scenario, starts)
        plans = []
        for i, (start, heading, path) in enumerate(zip(starts, headings, paths, strict=False)):
            t0 = time.perf_counter()
            answer = self._one(with_start_unchecked(scenario, start, heading), path, lower[i], n_steps)
            # the time of this start's pursuit and of its proofs (the path's own is pursuit's alone)
            plans.append(replace(answer, compute_seconds=path.compute_seconds + time.perf_counter() - t0))
        return plans

    def _one(self, s: Scenario, path: Plan, low: float, n_steps: int) -> Plan:
        """The answer for one start (``s.start`` headed ``s.start_heading``) from pursuit's ``path`` and the
        length bound ``low``."""
        closed = path.success and (path.details["steps"] <= low or self.config.classes_only)
        if math.isfinite(low) and not closed:
            low = max(low, heading_steps_bound(s, s.start, s.start_heading))  # needed: count the turn too
        if not path.success and low > n_steps:  # the bound alone: more steps than allowed, or none
            proof = "unreachable" if math.isinf(low) else "steps"
            return _no_path(self.method, path, "infeasible", _whole(low), proof)
        if path.success:
            path, lower = self._fewest(s, path, int(low))
            return _certificate(self.method, path, "feasible", lower)
        verdict, found = prove_infeasible(s, self.config, n_steps)
        proof = "reachable_set" if verdict == "infeasible" else None
        if verdict == "unknown":  # no proof for any number of steps: perhaps one within the steps allowed
            found, proven, _ = search_shorter(s, self.config, n_steps, int(low))
            low = max(low, proven)  # what the search proved stands, whatever the class
            if proven > n_steps:
                verdict, proof = "infeasible", "steps"
        if found is not None:
            found, lower = self._fewest(s, found, int(low))
            return _certificate(self.method, found, "feasible", lower)
        return _no_path(self.method, path, verdict, _whole(low), proof)

    def _fewest(self, scenario: Scenario, path: Plan, lower: int) -> tuple[Plan, int]:
        """Lower the step count of ``path`` or prove it optimal, within the budget: first by optimising the
        turns for one step fewer (a local search that can only find paths, each judged), then by the search
        over boxes of turn sequences, which can also prove that none exists. The optimisation runs for every
        step fewer, not only where it is the bound itself: pursuit's path can be far above the optimum (a
        heading away from the goal, a small turn limit), and one step at a time from the last path found it
        takes 63 steps off 67 random scenarios whose count was undecided (19 to 21 of them proven), for 8 %
        more time. With ``classes_only``, the path as it is."""
        steps, budget = path.details["steps"], self.config.max_work
        while steps > lower and budget > 0 and not self.config.classes_only:
            better = optimise_turns(scenario, path.details["actions"], steps - 1, self.config.tries)
            if better is not None:
                path, steps = better, better.details["steps"]
                continue
            better, proven, used = search_shorter(scenario, self.config, steps - 1, lower, budget)
            budget -= used
            if better is None:
                if proven < steps and self.config.wrap_work and \
                        wrap_refutes(scenario, scenario.start, steps - 1, self.config.wrap_work,
                                     self.config.wrap_windows)[0]:
                    return path, steps  # the wrap bound: no path of steps - 1 (module wrap)
                return path, max(lower, proven)
            path, steps = better, better.details["steps"]
        return path, lower


def steps_lower_bound(scenario: Scenario, points: np.ndarray) -> np.ndarray:
    """ceil((d - slack) / L) per point: no path of the step vehicle reaches the neighbourhood in fewer steps."""
    d = _length_bound(scenario, points)
    return np.maximum(np.ceil((d - _slack(scenario)) / scenario.step_length - 1e-9), 0.0)


def heading_steps_bound(scenario: Scenario, start, heading: float) -> int:
    """A lower bound on the steps from ``start`` headed ``heading`` that counts the turn: 0 where it does not
    apply. Smooth the vehicle's polyline between segment midpoints, with a virtual half step behind the
    start along its heading: each corner (a turn |d| <= max_turn between half steps of L / 2) becomes the arc
    tangent to both halves at their midpoints, of radius (L / 2) / tan(|d| / 2) >= r = (L / 2) / tan(max_turn
    / 2), no longer than the two halves and within delta = (L / 2) tan(max_turn / 4) of them (the corner's
    distance to the arc, the farthest the two curves get apart). So a path of n steps that reaches the
    neighbourhood clear of the zones gives a turn-limited path of radius r, from the point L / 2 behind the
    start with its heading, of length at most n L + L / 2, that reaches the disc of goal_radius + delta and
    stays clear of the zones shrunk by delta: n >= (D - L / 2) / L, D that path's exact shortest length
    (:func:`nogo.planners.dubins.turn_limited_route`). That planner needs every zone at least r wide and is
    exact where no zone reaches into the disc, and the smoothed path is clear only of the zones the half step
    behind the start misses; so the zones that fail any of the three are left out, which can only shorten D
    (with none left, D is the open plane's turn-limited length: the heading's cost alone). The proof rests on
    that planner's optimality. The bounds are left out too (the smoothed path and the half step behind may
    leave them): the plane's length is the shorter. Where the heading is far from the free path's first leg,
    it is much tighter than :func:`steps_lower_bound`."""
    length, turn = scenario.step_length, scenario.max_turn
    rho = length / 2 / math.tan(turn / 2)
    delta = length / 2 * math.tan(turn / 4) + 10 * ZONE_TOLERANCE
    back = np.asarray(start, dtype=float) - length / 2 * np.array([math.cos(heading), math.sin(heading)])
    if rho <= 1e-9 * length:
        return 0
    reach = scenario.goal_radius + delta
    zones = tuple(Zone(z.center, z.radius - delta) for z in scenario.zones
                  if z.radius - delta >= rho and math.dist(z.center, scenario.goal) > z.radius - delta + reach
                  and segment_point_distance(back, start, np.array([z.center], dtype=float))[0, 0] >= z.radius)
    relaxed = replace_unchecked(scenario, start=(float(back[0]), float(back[1])), start_heading=float(heading),
                                zones=zones, goal_radius=reach, turn_radius=rho, bounds=PLANE)
    route, exact = turn_limited_route(relaxed, float(heading), "neighbourhood")
    if route is None or not exact:
        return 0  # "no route" from that planner is not a proof
    d = route.length * (1 - 1e-9) - _slack(scenario)
    return max(math.ceil((d - length / 2) / length - 1e-9), 0)


def _slack(scenario: Scenario) -> float:
    return 10 * ZONE_TOLERANCE * len(scenario.zones)


def _length_bound(scenario: Scenario, points: np.ndarray) -> np.ndarray:
    """A lower bound of the length of any clear path from each point to the neighbourhood: one zone (inside the
    bounds), the exact length to it; several (or bounds that cut the zone), the exact length to the goal less
    goal_radius (where no zone reaches into the neighbourhood); else the straight distance; inf where the goal
    cannot be reached."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros(0)
    goal = np.asarray(scenario.goal, dtype=float)
    straight = np.maximum(np.linalg.norm(points - goal, axis=1) - scenario.goal_radius, 0.0)
    if not closed_form(scenario):  # several zones, or one the bounds cut: the graph, vectorised
        if any(math.dist(scenario.goal, z.center) <= z.radius + scenario.goal_radius for z in scenario.zones):
            return straight  # a zone reaches into the neighbourhood: the step below would not be clear
        # a clear path to the neighbourhood, then straight on inside it to the goal, is a path to the goal
        with np.errstate(invalid="ignore"):
            to_goal = exact_lengths(scenario, np.clip(points, -1e8, 1e8)) - scenario.goal_radius
        return np.where(np.isnan(to_goal), straight, np.maximum(to_goal, straight))
    z = scenario.zones[0]
    if math.dist(scenario.goal, z.center) ** 2 - z.radius**2 < scenario.goal_radius**2:
        return straight  # the closed form to the neighbourhood needs a straight last leg of goal_radius
    with np.errstate(invalid="ignore"):
        exact = exact_lengths_to_neighbourhood(scenario, np.clip(points, -1e8, 1e8))
    return np.where(np.isfinite(exact), np.maximum(exact, straight), straight)


# ---- boxes of turn sequences ------------------------------------------------------------------------------


@dataclass
class _Boxes:
    """One depth of the search: per box, the trajectory of its mid turns and how far any other can be."""

    pos: np.ndarray       # (n, 2) mid position
    phi: np.ndarray       # (n,) mid heading
    half: np.ndarray      # (n,) half width of the heading interval
    rho: np.ndarray       # (n,) radius around pos holding every trajectory of the box
    clean: np.ndarray     # (n,) the mid trajectory itself has had no event yet
    reachable: np.ndarray  # (n,) some trajectory of the box may already have reached the neighbourhood
    actions: np.ndarray   # (n, depth) the mid turns

    def take(self, keep: np.ndarray) -> _Boxes:
        return _Boxes(*(getattr(self, f)[keep] for f in
                        ("pos", "phi", "half", "rho", "clean", "reachable", "actions")))


def _root(scenario: Scenario) -> _Boxes:
    return _Boxes(np.array([scenario.start], dtype=float), np.array([initial_heading(scenario, scenario.start)]),
                  np.zeros(1), np.zeros(1), np.ones(1, dtype=bool), np.zeros(1, dtype=bool), np.zeros((1, 0)))


def _expand(scenario: Scenario, boxes: _Boxes, k: int) -> tuple[_Boxes, np.ndarray]:
    """Each box split into k children by the next turn; returns them and where each mid trajectory reached."""
    a_max = scenario.max_turn
    width = 2 * a_max / k
    mids = -a_max + (np.arange(k) + 0.5) * width
    n = len(boxes.pos)
    pos, phi = np.repeat(boxes.pos, k, axis=0), np.repeat(boxes.phi, k)
    turns = np.tile(mids, n)
    o = step_vehicle(scenario).step(pos, phi, turns)
    half = np.repeat(boxes.half, k) + width / 2
    rho = np.repeat(boxes.rho, k) + scenario.step_length * np.minimum(half, 2.0) + ROUNDING * (
        1.0 + np.abs(o.positions).max(axis=1))
    clean = np.repeat(boxes.clean, k) & (o.events < 0)
    reached_now = np.repeat(boxes.clean, k) & (o.events == REACHED)
    goal = np.asarray(scenario.goal, dtype=float)[None]  # the segments of the box: within rho of the mid one's
    may = segment_point_distance(pos, o.positions, goal)[:, 0] <= scenario.goal_radius + rho
    reachable = np.repeat(boxes.reachable, k) | may
    actions = np.hstack([np.repeat(boxes.actions, k, axis=0), o.actions[:, None]])
    return _Boxes(o.positions, o.headings, half, rho, clean, reachable, actions), reached_now


def _dead(scenario: Scenario, boxes: _Boxes) -> np.ndarray:
    """Boxes all of whose trajectories have failed by now (and none can have reached the goal first)."""
    inside = np.zeros(len(boxes.pos), dtype=bool)
    for z in scenario.zones:
        d = np.linalg.norm(boxes.pos - np.asarray(z.center), axis=1)
        inside |= d + boxes.rho < z.radius - ZONE_TOLERANCE
    (x0, x1), (y0, y1) = scenario.bounds
    x, y, r = boxes.pos[:, 0], boxes.pos[:, 1], boxes.rho
    outside = (x + r < x0) | (x - r > x1) | (y + r < y0) | (y - r > y1)
    return (inside | outside) & ~boxes.reachable


def _replay(scenario: Scenario, boxes: _Boxes, chosen: np.ndarray, n_steps: int) -> Plan | None:
    """The first judged path among the chosen boxes' mid turns, each followed by the pursuit controller (one
    batched pursuit from all their end states); None where none gets there."""
    depth = boxes.actions.shape[1]
    if len(chosen) == 0 or depth >= n_steps:
        return None
    rest = PursuitPlanner(steps=max(n_steps - depth, 1)).plan_many(scenario, boxes.pos[chosen], boxes.phi[chosen])
    for i, tail in zip(chosen, rest, strict=False):
        if tail.success:
            head = _mid_path(scenario, boxes.actions[i])
            found = _path(scenario, np.vstack([head[0], tail.points[1:]]),
                          np.concatenate([head[1], tail.details["actions"]]))
            if found is not None:
                return found
    return None


def _path(scenario: Scenario, pts: np.ndarray, actions: np.ndarray) -> Plan | None:
    verdict = judge_path(scenario, pts, stop_at_goal=True)
    if not verdict.success:
        return None
    k = len(pts) - 1
    return Plan("vehicle", pts, np.arange(k + 1) * scenario.dt, True, "reached", float(np.linalg.norm(
        np.diff(pts, axis=0), axis=1).sum()), k * scenario.dt, 0.0, {"steps": k, "actions": np.asarray(actions)})


def prove_infeasible(scenario: Scenario, config: VehicleConfig, n_steps: int) -> tuple[str, Plan | None]:
    """('infeasible', None) with a proof, ('feasible', path) where a path of at most ``n_steps`` steps turned
    up, else ('unknown', None). Every split first with ``max_nodes`` boxes a depth; where that leaves the
    answer unknown, the splits the cap stopped short of ``max_depth`` go on from where they stopped with
    ``proof_nodes`` (a proof that closes under the smaller cap, as on the paper grid, costs no more: 0.3 s for
    its 51, 1.3 s with the larger cap alone)."""
    pending = [(k, _root(scenario), 0) for k in config.splits]
    caps = (config.max_nodes,) + ((config.proof_nodes,) if config.proof_nodes > config.max_nodes else ())
    for cap in caps:
        stopped = []
        for k, boxes, depth in pending:
            if len(boxes.pos) * k > cap:  # a split as wide at the depth where the smaller cap stopped it
                continue
            verdict, found, boxes, depth = _deepen(scenario, config, n_steps, k, boxes, depth, cap)
            if verdict != "unknown":
                return verdict, found
            if depth < config.max_depth:
                stopped.append((k, boxes, depth))
        pending = stopped
    return "unknown", None


def _deepen(scenario: Scenario, config: VehicleConfig, n_steps: int, k: int, boxes: _Boxes, depth: int,
            cap: int) -> tuple[str, Plan | None, _Boxes, int]:
    """The proof's boxes of one split (``k`` pieces a turn) from ``depth`` on, until they all fail
    (infeasible), a path turns up (feasible), ``max_depth`` is reached or more than ``cap`` are kept (unknown,
    with the boxes and the depth reached)."""
    while depth < config.max_depth and len(boxes.pos) * k <= cap:
        depth += 1
        boxes, reached = _expand(scenario, boxes, k)
        if reached.any() and depth <= n_steps:  # a path of more steps than allowed proves nothing
            found = _path(scenario, *_mid_path(scenario, boxes.actions[int(np.argmax(reached))]))
            if found is not None:
                return "feasible", found, boxes, depth
        boxes = boxes.take(~_dead(scenario, boxes))
        if len(boxes.pos) == 0:
            return "infeasible", None, boxes, depth
    found = _replay(scenario, boxes, _spread(boxes, 64), n_steps)
    return ("feasible", found, boxes, depth) if found is not None else ("unknown", None, boxes, depth)


def _spread(boxes: _Boxes, n: int) -> np.ndarray:
    """Up to n of the live boxes whose mid trajectory is still clean (ran the whole depth without an event),
    spread over them."""
    live = np.flatnonzero(boxes.clean)
    return live[np.linspace(0, len(live) - 1, min(n, len(live))).astype(int)] if len(live) else live


def search_shorter(scenario: Scenario, config: VehicleConfig, target: int, lower: int,
                   budget: int | None = None) -> tuple[Plan | None, int, int]:
    """A path of at most ``target`` steps, or the best lower bound proven when there is none (``target + 1``
    when every box was refuted). A box is refuted when all its trajectories have failed, or when every one
    still running needs more than ``target`` steps in all; a box one of whose trajectories may have reached the
    neighbourhood is never refuted (it stays open, and bounds the answer by the step it may have reached at).
    At most ``budget`` boxes (default ``config.max_work``) are examined a round; the third value is how many
    were, all rounds together."""
    proven, work = lower, 0
    limit = config.max_work if budget is None else budget
    for k in config.splits:
        boxes, bound, start = _root(scenario), target + 1, work
        for depth in range(1, target + 1):
            boxes, reached = _expand(scenario, boxes, k)
            work += len(boxes.pos)
            if reached.any():
                found = _path(scenario, *_mid_path(scenario, boxes.actions[int(np.argmax(reached))]))
                if found is not None:
                    return found, lower, work
            if boxes.reachable.any():
                bound = min(bound, depth)  # some trajectory may have reached here: nothing proven beyond
                boxes = boxes.take(~boxes.reachable)
            need = _steps_needed(scenario, boxes)
            keep = ~_dead(scenario, boxes) & (depth + need <= target)
            boxes = boxes.take(keep)
            if len(boxes.pos) == 0:
                break
            if len(boxes.pos) * k > config.max_nodes or work - start > limit:
                bound = min(bound, depth + int(need[keep].min()))
                break
        proven = max(proven, bound)
        if bound > target:
            return None, target + 1, work
    return None, proven, work


def optimise_turns(scenario: Scenario, actions: np.ndarray, target: int, tries: int) -> Plan | None:
    """A judged path of at most ``target`` steps, found by SLSQP over the turns (in [-max_turn, max_turn]):
    minimise the last segment's closest approach to the goal, every segment kept clear of every zone (its
    closest approach to the centre at least the radius) and every point inside the bounds, with the exact
    gradients of :class:`_TurnProblem`. Starts from the first ``target`` turns of ``actions``, then from
    seeded perturbations of them. Only finds; proves nothing."""
    from scipy.optimize import minimize  # heavy (0.5 s): only when a path is one step from its bound

    if target < 1 or tries < 1:
        return None
    a_max = scenario.max_turn
    problem = _TurnProblem(scenario)
    first = np.zeros(target)
    first[:min(target, len(actions))] = np.asarray(actions, dtype=float)[:target]
    rng = np.random.default_rng(0)
    for k in range(tries):
        guess = first if k == 0 else np.clip(first + rng.normal(0.0, 0.1 * a_max * k, target), -a_max, a_max)
        res = minimize(problem.miss, guess, jac=problem.miss_gradient, method="SLSQP",
                       bounds=[(-a_max, a_max)] * target,
                       constraints=[{"type": "ineq", "fun": problem.clear, "jac": problem.clear_jacobian}],
                       options={"maxiter": 200, "ftol": 1e-10})
        turns = np.clip(res.x, -a_max, a_max)
        found = _path(scenario, *_mid_path(scenario, turns))
        if found is not None:
            return found
    return None


class _TurnProblem:
    """The functions :func:`optimise_turns` hands SLSQP, with their exact gradients. Points p_k = p_0 + L sum_{i
    <= k} e(phi_i), phi_i = phi_0 + sum_{j <= i} d_j, so dp_k / dd_j = L (C_k - C_{j-1}) for j <= k (else 0),
    C_k = sum_{i <= k} e'(phi_i), e' = (-sin, cos); each closest approach moves as
    :func:`nogo.geometry.segment_point_closest` says."""

    def __init__(self, scenario: Scenario):
        self.length = scenario.step_length
        self.start = np.asarray(scenario.start, dtype=float)
        self.phi0 = initial_heading(scenario, scenario.start)
        self.goal = np.asarray(scenario.goal, dtype=float)
        self.centers = np.array([z.center for z in scenario.zones], dtype=float).reshape(-1, 2)
        self.radii = np.array([z.radius for z in scenario.zones]) + 10 * ZONE_TOLERANCE
        (self.x0, self.x1), (self.y0, self.y1) = scenario.bounds

    def points(self, d):
        """Points (n + 1, 2)."""
        phi = self.phi0 + np.cumsum(d)
        e = np.column_stack([np.cos(phi), np.sin(phi)])
        return self.start + np.vstack([np.zeros(2), self.length * np.cumsum(e, axis=0)])

    def points_jacobian(self, d):
        """Points (n + 1, 2) and their derivatives (n + 1, 2, n) with respect to the turns."""
        phi = self.phi0 + np.cumsum(d)
        e = np.column_stack([np.cos(phi), np.sin(phi)])
        pts = self.start + np.vstack([np.zeros(2), self.length * np.cumsum(e, axis=0)])
        c = np.vstack([np.zeros(2), np.cumsum(np.column_stack([-e[:, 1], e[:, 0]]), axis=0)])  # C_0 = 0
        n = len(d)
        k, j = np.arange(n + 1)[:, None], np.arange(n)[None, :]
        jac = self.length * (c[:, None, :] - c[None, :n, :]).transpose(0, 2, 1)  # [k, :, j] = L (C_k - C_j)
        return pts, np.where((j < k)[:, None, :], jac, 0.0)

    def miss(self, d):
        pts = self.points(d)
        return float(segment_point_distance(pts[-2], pts[-1], self.goal)[0, 0])

    def miss_gradient(self, d):
        pts, jac = self.points_jacobian(d)
        _, t, unit = segment_point_closest(pts[-2], pts[-1], self.goal)
        t, unit = t[0, 0], unit[0, 0]
        return unit @ ((1 - t) * jac[-2] + t * jac[-1])

    def clear(self, d):
        pts = self.points(d)
        zone = (segment_point_distance(pts[:-1], pts[1:], self.centers) - self.radii).ravel()
        return np.concatenate([zone, pts[1:, 0] - self.x0, self.x1 - pts[1:, 0], pts[1:, 1] - self.y0,
                               self.y1 - pts[1:, 1]])

    def clear_jacobian(self, d):
        pts, jac = self.points_jacobian(d)
        _, t, unit = segment_point_closest(pts[:-1], pts[1:], self.centers)  # (m, q), (m, q, 2)
        along = (1 - t)[..., None, None] * jac[:-1, None] + t[..., None, None] * jac[1:, None]  # (m, q, 2, n)
        zone = np.einsum("mqx,mqxn->mqn", unit, along).reshape(-1, len(d))
        return np.vstack([zone, jac[1:, 0], -jac[1:, 0], jac[1:, 1], -jac[1:, 1]])


def _steps_needed(scenario: Scenario, boxes: _Boxes) -> np.ndarray:
    """Steps every trajectory of each box still needs: the length bound at the mid point less rho (the exact
    one only where the box's disc is clear of every zone, since it is 1-Lipschitz only along clear segments;
    the straight distance to the neighbourhood elsewhere). Bounds that cut a zone's circle make the exact
    length that of the box, 1-Lipschitz along segments in it: where the disc leaves the box, the plane's."""
    clear = np.ones(len(boxes.pos), dtype=bool)
    for z in scenario.zones:
        clear &= np.linalg.norm(boxes.pos - np.asarray(z.center), axis=1) - boxes.rho > z.radius
    goal = np.asarray(scenario.goal, dtype=float)
    straight = np.maximum(np.linalg.norm(boxes.pos - goal, axis=1) - scenario.goal_radius, 0.0)
    exact = _length_bound(scenario, boxes.pos)
    bounds = cutting_bounds(scenario)
    if bounds is not None:
        r = boxes.rho[:, None]
        out = ~(in_box(boxes.pos - r, bounds) & in_box(boxes.pos + r, bounds))  # the disc's square leaves the box
        if out.any():
            exact[out] = _length_bound(replace_unchecked(scenario, bounds=PLANE), boxes.pos[out])
    d = np.where(clear, exact, straight) - boxes.rho - _slack(scenario)
    return np.maximum(np.ceil(d / scenario.step_length - 1e-9), 0.0).astype(int)


def _mid_path(scenario: Scenario, actions: np.ndarray):
    traj = step_vehicle(scenario).drive(lambda pos, phi, k: np.full(len(pos), actions[k]), [scenario.start],
                                        [initial_heading(scenario, scenario.start)], len(actions))
    k = int(traj.n_steps[0])
    return traj.positions[0, :k + 1], traj.actions[0, :k]


def _certificate(method: str, path: Plan, cls: str, lower: int) -> Plan:
    steps = int(path.details["steps"])
    details = dict(path.details, **{"class": cls, "steps": steps, "steps_lower_bound": lower,
                                    "optimal": steps == lower})
    return replace(path, method=method, details=details)


def _whole(lower: float) -> int | None:
    """A step bound as a whole number; None where it is infinite (no path at all)."""
    return None if math.isinf(lower) else int(lower)


def _no_path(method: str, path: Plan, cls: str, lower: int | None, proof: str | None) -> Plan:
    """No path: ``cls`` infeasible with its ``proof`` (``"unreachable"``, ``"steps"`` or ``"reachable_set"``),
    or unknown (``proof`` None)."""
    start = np.asarray(path.points[:1], dtype=float)
    reason = "infeasible" if cls == "infeasible" else "unknown"
    return Plan(method, start, np.zeros(1), False, reason, math.nan, math.nan, 0.0,
                {"class": cls, "steps": None, "steps_lower_bound": lower, "proof": proof,
                 "pursuit_reason": path.reason})
