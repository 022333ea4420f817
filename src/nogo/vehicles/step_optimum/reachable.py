"""Reachable sets of the step vehicle as boxes of turn sequences: the proof that no turn sequence reaches the
neighbourhood, and the search for a path of fewer steps that can also prove none exists."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, segment_point_distance
from nogo.result import Plan
from nogo.scenario import Scenario, replace_unchecked
from nogo.shortest.visibility import PLANE, cutting_bounds, in_box
from nogo.vehicles.pursuit import pursuit_plans
from nogo.vehicles.step import initial_heading, step_vehicle
from nogo.vehicles.step_optimum.bounds import _length_bound, _slack
from nogo.vehicles.step_optimum.config import REACHED, ROUNDING, StepOptimumConfig
from nogo.vehicles.step_optimum.turns import _mid_path, _path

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
    rest = pursuit_plans(scenario, boxes.pos[chosen], boxes.phi[chosen], max(n_steps - depth, 1))
    for i, tail in zip(chosen, rest, strict=False):
        if tail.success:
            head = _mid_path(scenario, boxes.actions[i])
            found = _path(scenario, np.vstack([head[0], tail.points[1:]]),
                          np.concatenate([head[1], tail.details["actions"]]))
            if found is not None:
                return found
    return None




def prove_infeasible(scenario: Scenario, config: StepOptimumConfig, n_steps: int) -> tuple[str, Plan | None]:
    """('infeasible', None) with a proof, ('feasible', path) where a path of at most ``n_steps`` steps turned
    up, else ('unknown', None). Every split first with ``max_nodes`` boxes a depth; where that leaves the
    answer unknown, the splits the cap stopped short of ``max_depth`` go on from where they stopped with
    ``proof_nodes`` (a proof that closes under the smaller cap costs no more)."""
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


def _deepen(scenario: Scenario, config: StepOptimumConfig, n_steps: int, k: int, boxes: _Boxes, depth: int,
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


def search_shorter(scenario: Scenario, config: StepOptimumConfig, target: int, lower: int,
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
