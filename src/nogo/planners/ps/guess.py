"""Initial guesses for the pseudo-spectral planner, and the mesh they suggest."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nogo.errors import NogoError
from nogo.geometry import first_disc_entry, shortcut_polyline
from nogo.planners.path_options import PathOptions
from nogo.planners.ps.grid_guess import grid_path, taut_route
from nogo.planners.ps.lgl import lgl_nodes
from nogo.planners.ps.moving_guess import moving_guesses
from nogo.planners.ps.transcription import per_interval
from nogo.result import Plan, judge_path
from nogo.scenario import Scenario, replace_unchecked
from nogo.shortest.routes import Route, route_states
from nogo.vehicles.step import fixed_start_heading, initial_heading


@dataclass(frozen=True)
class Guesses:
    """What the PS planner starts from."""

    polylines: list
    """Routes or polylines to solve from (each solved, the best kept); empty: no route exists."""
    note: str
    """What was done, for ``details["init"]``."""
    good: bool
    """Close to an optimum (the exact route, or a Plan the judge passes to the goal's neighbourhood, as a
    rollout that reached it; a failed one is rougher): the solvers start with a small barrier parameter."""
    corners: float = 0.0
    """The polylines' corners that turn by at most this (radians) are rounded when they are traversed: a step
    vehicle's (``max_turn``) in a Plan used as it is (its velocity and acceleration then continuous); 0: none
    (a shortened Plan's few corners join segments of very unequal length, where rounding bends the curve)."""


def initial_guesses(scenario: Scenario, init, target: PathOptions = PathOptions(), shorten: bool = True,
                    margin: float = 0.0) -> Guesses:
    """The guesses for ``init``. ``exact`` is the exact route of the same vehicle to the same end round the
    zones grown by ``margin`` (:func:`node_route`). A Plan that
    ends at the goal clear of the zones, or reaches the goal's neighbourhood clear of them (an agent's rollout
    that succeeded), is the guess, shortened (``shorten``, see :func:`_shortened`): its vertices that straight
    segments clear of the zones can skip without passing a zone on the other side are left out, so the guess
    keeps the Plan's side of every zone (and so the local optimum it leads to) but not its detours (from a
    start inside the neighbourhood, where a first step may overshoot the goal, the line to the goal). One that
    does not (a rollout that entered a zone, left the bounds or ran out of steps) is cut at its first event and
    completed to the goal as the straight guess is: straight on where that is clear, else one detour on each
    side of the first zone it crosses (both solved, the faster kept)."""
    if isinstance(init, Plan):
        points = np.asarray(init.points, float)
        verdict = judge_path(scenario, points, stop_at_goal=True)
        if len(points) < 2:
            return Guesses([points], f"plan ({init.method})", verdict.success)
        if np.array_equal(points[-1], scenario.goal) and judge_path(scenario, points, stop_at_goal=False).success:
            return _shortened(scenario, points, init, shorten, target)  # a whole path to the goal, clear
        head = points[:verdict.segment + 1] if verdict.segment >= 0 else points
        if verdict.point is not None:  # cut where the first event happened
            head = np.vstack([head, verdict.point])
        if verdict.success:
            if verdict.segment > 0 or target.to == "neighbourhood":
                return _shortened(scenario, points, init, shorten, target)  # its last step ends inside it
            # a start inside the neighbourhood: the first step may overshoot the goal, which the turn-limited
            # vehicle could not come back to; the line to the goal
            return Guesses([np.array([points[0], scenario.goal])],
                           f"plan ({init.method}) from inside the neighbourhood", True)
        tails, _ = _straight_on(scenario, head[-1])
        return Guesses([np.vstack([head[:-1], tail]) for tail in tails],
                       f"plan ({init.method}) to its {verdict.reason} point, then straight on (a detour each side "
                       "of a zone in the way, best kept)", False, _step_corners(scenario))
    if init == "exact":
        route = node_route(scenario, target, margin)
        return Guesses([route] if route is not None else [], "exact", True)
    if init == "straight":
        return Guesses(*_straight_on(scenario, np.asarray(scenario.start, dtype=float)), False)
    if init == "grid" and any(z.dynamic for z in scenario.zones):
        return Guesses(moving_guesses(scenario), "grid round the zones where the vehicle meets them", False)
    if init == "grid":
        path = grid_path(scenario)
        taut = None if path is None or target.drives.limits_turns else taut_route(scenario, path)
        return Guesses([] if path is None else [path if taut is None else taut], "grid (no exact planner)", True)
    raise NogoError(f"init must be 'exact', 'grid', 'straight' or a Plan, got {init!r}")


def node_route(scenario: Scenario, target: PathOptions, margin: float) -> Route | None:
    """The exact route of the target's vehicle to its end (with the scenario's fixed start heading) round the
    zones grown by ``margin`` (relative): the PS nodes keep that much farther from each centre
    (:attr:`nogo.planners.ps.config.PSConfig.node_margin`), so this route is the continuous answer to the
    problem the transcription discretises, and as the first guess it meets the nodes' zone rows as well as
    the dynamics. Where a grown zone holds the start or the goal (a start
    closer to an edge than the margin), the route round the zones themselves; None where none exists."""
    drives = target.drives
    heading = initial_heading(scenario, scenario.start) if drives.pins_heading else fixed_start_heading(scenario)
    grown = tuple(replace(z, radius=z.radius * (1 + margin)) for z in scenario.zones)
    if margin > 0 and all(math.dist(p, z.center) >= z.radius for p in (scenario.start, scenario.goal)
                          for z in grown):
        scenario = replace_unchecked(scenario, zones=grown)  # a start outside the bounds is planned, then judged
    return drives.route(scenario, heading, target.to)[0]


def _shortened(scenario: Scenario, points: np.ndarray, init: Plan, shorten: bool, target: PathOptions) -> Guesses:
    """A clear Plan's polyline as the one good guess, shortened by :func:`nogo.geometry.shortcut_polyline`
    where ``shorten``. To the goal, the polyline first goes on from its last point (inside the neighbourhood)
    to the goal where that segment is clear, so that the guess ends where the path must (a guess that stops
    short of the goal leaves the solver to stretch it)."""
    if not shorten:
        return Guesses([points], f"plan ({init.method})", True, _step_corners(scenario))
    centers, radii = _zones(scenario)
    goal = np.asarray(scenario.goal, dtype=float)
    if target.to == "goal" and not np.array_equal(points[-1], goal) \
            and not np.isfinite(first_disc_entry(points[-1:], goal[None], centers, radii)).any():
        points = np.vstack([points, goal])
    short = shortcut_polyline(points, centers, radii)
    return Guesses([short], f"plan ({init.method}), shortened from {len(init.points)} to {len(short)} points", True)


def _step_corners(scenario: Scenario) -> float:
    """A step vehicle's corners (turns up to ``max_turn``, with the rounding of its headings), to be rounded
    in a Plan used as it is."""
    return scenario.max_turn * (1 + 1e-9)


def _zones(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The zones' centres (m, 2) and radii (m)."""
    return np.array([z.center for z in scenario.zones]), np.array([z.radius for z in scenario.zones])


def _straight_on(scenario: Scenario, start: np.ndarray) -> tuple[list[np.ndarray], str]:
    """The line from ``start`` to the goal where it is clear; else two lines bent round the first zone it
    crosses, one on each side (through the zone's centre moved 1.3 radii along the line's normal)."""
    goal = np.asarray(scenario.goal, dtype=float)
    line = np.array([start, goal])
    centers, radii = _zones(scenario)
    t = first_disc_entry(start, goal, centers, radii)[0]
    if not np.isfinite(t).any() or np.linalg.norm(goal - start) == 0:
        return [line], "straight (clear)"
    j = int(np.argmin(t))
    d = goal - start
    normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    c = centers[j]
    detours = [np.array([start, c + normal * side * 1.3 * radii[j], goal]) for side in (1, -1)]
    return detours, "straight (one detour on each side of the first zone crossed, best kept)"


def initial_mesh(guess, n_intervals: int) -> np.ndarray:
    """Interval boundaries as fractions of t_f. For an exact route they fall on its tangent points, so that
    no interval holds a jump in curvature (polynomials then fit straight legs exactly and arcs spectrally):
    every leg gets one interval, the rest go to the longest legs. Otherwise the mesh is uniform. Legs shorter
    than 1e-6 of the route (a tangency's rounding) join their neighbour rather than get an interval."""
    lengths = mesh_legs(guess)
    if lengths is None or len(lengths) > n_intervals or len(lengths) == 1:
        return np.linspace(0.0, 1.0, n_intervals + 1)
    counts = np.ones(len(lengths), dtype=int)
    for _ in range(n_intervals - len(lengths)):
        counts[np.argmax(lengths / counts)] += 1
    edges = np.concatenate([[0.0], np.cumsum(lengths)]) / lengths.sum()
    parts = [np.linspace(edges[k], edges[k + 1], counts[k] + 1)[:-1] for k in range(len(lengths))]
    return np.concatenate([*parts, [1.0]])


def mesh_legs(guess) -> np.ndarray | None:
    """The lengths of a route's legs, a leg shorter than 1e-6 of the whole added to the one before it (to the
    next, for the first); None for a polyline."""
    if not isinstance(guess, Route):
        return None
    out: list[float] = []
    carry = 0.0
    for leg in guess.legs:
        if leg.length < 1e-6 * guess.length:
            if out:
                out[-1] += leg.length
            else:
                carry += leg.length
            continue
        out.append(leg.length + carry)
        carry = 0.0
    return np.array(out if out else [guess.length])


def guess_on_mesh(guess, fractions: np.ndarray, n_nodes: int, speed: float, round_corners: float = 0.0):
    """A route or polyline traversed at constant speed, sampled at the mesh's node times: X, U, t_f. A
    polyline's corners that turn by at most ``round_corners`` radians (a step vehicle's, for a rollout) are
    rounded (:func:`smooth_states`), so that velocity and acceleration are continuous there; 0: none."""
    if isinstance(guess, Route):
        tf = guess.length / speed
        times = node_times(fractions, n_nodes, tf)
        pos, tan, _ = route_states(guess, times * speed)
        x = np.column_stack([pos, speed * tan])
        return x, speed**2 * _interval_curvatures(guess, fractions, n_nodes), tf
    points = guess
    if round_corners > 0:
        pts = _distinct(np.asarray(points, dtype=float))
        if len(pts) >= 3:
            length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
            tf = length / speed
            times = node_times(fractions, n_nodes, tf)
            pos, tan, curv = smooth_states(pts, np.clip(times * speed, 0.0, length), round_corners)
            x = np.column_stack([pos, speed * tan])
            return x, per_interval(speed**2 * curv, len(fractions) - 1, n_nodes), tf
    seg = np.diff(points, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    keep = seg_len > 1e-12
    seg, seg_len = seg[keep], seg_len[keep]
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    tf = cum[-1] / speed
    times = node_times(fractions, n_nodes, tf)
    s = np.clip(times * speed, 0.0, cum[-1])
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    pos = np.asarray(points)[:-1][keep][k] + ((s - cum[k]) / seg_len[k])[:, None] * seg[k]
    vel = speed * seg[k] / seg_len[k][:, None]
    x = np.column_stack([pos, vel])
    acc = np.gradient(vel, times, axis=0) if len(times) > 2 else np.zeros_like(vel)
    n_i = len(fractions) - 1
    u = per_interval(acc, n_i, n_nodes)
    return x, np.nan_to_num(u), tf


def _interval_curvatures(route: Route, fractions: np.ndarray, n_nodes: int) -> np.ndarray:
    """The route's curvature vectors at each interval's nodes, shape (n_intervals, n_nodes, 2), an interval's
    end nodes taking the curvature of the leg inside the interval: the controls belong to their interval, and
    at a tangent point on an interval boundary (where the mesh puts one) the curvature jumps, so the node
    shared by two intervals has one control for each side (the leg's own, not its neighbour's, which would
    leave the collocated dynamics |U| h / 2 off there)."""
    tau = lgl_nodes(n_nodes)
    inward = 1e-9 * route.length
    out = np.empty((len(fractions) - 1, n_nodes, 2))
    for i in range(len(fractions) - 1):
        a, b = fractions[i] * route.length, fractions[i + 1] * route.length
        s = a + (tau + 1) / 2 * (b - a)
        s = np.clip(s, a + min(inward, (b - a) / 4), b - min(inward, (b - a) / 4))
        out[i] = route_states(route, s)[2]
    return out


def _distinct(points: np.ndarray) -> np.ndarray:
    """The polyline without repeated points (segments shorter than 1e-12)."""
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-12])
    return points[keep]


def smooth_states(points: np.ndarray, s: np.ndarray, max_corner: float = math.pi) -> tuple[np.ndarray, ...]:
    """Position, unit tangent and curvature vector at chord-length parameters ``s`` along the curve through
    ``points`` (distinct) with its corners of at most ``max_corner`` radians rounded: on segment k of length L
    the cubic Hermite from P_k to P_k+1 with end derivatives L m_k+, L m_k+1-. At a rounded corner both
    tangents m are the unit direction of P_k+1 - P_k-1 (Catmull-Rom: the curve turns there half-way between
    its segments' directions, as a step vehicle's path does); at a sharper corner each is its own segment's
    direction (the corner is kept, and a segment between two kept corners stays straight); at an end, the
    neighbour's tangent reflected in the end segment (as on a circle through the points). Through points on a
    circle a chord L apart the curvature is then within a few % of the circle's."""
    seg = np.diff(points, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    unit = seg / lengths[:, None]
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    inner = points[2:] - points[:-2]
    inner = inner / np.linalg.norm(inner, axis=1)[:, None]
    turn = np.arccos(np.clip((unit[:-1] * unit[1:]).sum(axis=1), -1.0, 1.0))
    rounded = (turn <= max_corner)[:, None]
    arrive = np.vstack([[np.nan, np.nan], np.where(rounded, inner, unit[:-1]), [np.nan, np.nan]])
    leave = np.vstack([[np.nan, np.nan], np.where(rounded, inner, unit[1:]), [np.nan, np.nan]])
    leave[0] = 2 * (arrive[1] @ unit[0]) * unit[0] - arrive[1] if rounded[0, 0] else unit[0]
    arrive[-1] = 2 * (leave[-2] @ unit[-1]) * unit[-1] - leave[-2] if rounded[-1, 0] else unit[-1]
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    L = lengths[k][:, None]
    t = ((s - cum[k]) / lengths[k])[:, None]
    p0, p1, m0, m1 = points[k], points[k + 1], L * leave[k], L * arrive[k + 1]
    h = (2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2)
    dh = (6 * t**2 - 6 * t, 3 * t**2 - 4 * t + 1, -6 * t**2 + 6 * t, 3 * t**2 - 2 * t)
    d2h = (12 * t - 6, 6 * t - 4, -12 * t + 6, 6 * t - 2)
    pos = h[0] * p0 + h[1] * m0 + h[2] * p1 + h[3] * m1
    d1 = (dh[0] * p0 + dh[1] * m0 + dh[2] * p1 + dh[3] * m1) / L
    d2 = (d2h[0] * p0 + d2h[1] * m0 + d2h[2] * p1 + d2h[3] * m1) / L**2
    speed = np.linalg.norm(d1, axis=1)[:, None]
    tan = d1 / speed
    curv = (d2 - (d2 * tan).sum(axis=1)[:, None] * tan) / speed**2  # d^2 P / d(arc length)^2
    return pos, tan, curv


def node_times(fractions: np.ndarray, n_nodes: int, tf: float) -> np.ndarray:
    """Times of the distinct (global) nodes of a mesh."""
    tau = lgl_nodes(n_nodes)
    out = [tf * (fractions[0])]
    for i in range(len(fractions) - 1):
        a, b = fractions[i], fractions[i + 1]
        out.extend(tf * (a + (tau[1:] + 1) / 2 * (b - a)))
    return np.array(out)
