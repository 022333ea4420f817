"""Compiled inner loops of a trained agent (numba): the policy's forward pass (the actor, and where asked the
critic's choice among turns), and a whole closed-loop rollout.

Both are written once and used for one start and for thousands alike, so a start's path is bit for bit the
same alone or in a batch (each output is summed over its inputs in order, no reassociation, no fused
multiply-add). The rollout repeats, in compiled form, what one step of :mod:`nogo.vehicles.step` does: the
observation of :mod:`nogo.rl.observation` (:func:`observe`, which training calls too), the clipping,
eqs. (6)-(7), the wrap of the heading; the events along the path are then decided by the one segment
judge on all segments at once (:mod:`nogo.kernels`: the arithmetic numpy runs for every other path,
compiled). A test holds the rollout to :meth:`nogo.vehicles.step.StepVehicle.drive` stepping the same policy bit
for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from nogo.rl.observation import NEAREST

RELU, TANH, IDENTITY = 0, 1, 2
ACTIVATION_CODES = {"ReLU": RELU, "Tanh": TANH, "Identity": IDENTITY}


@numba.njit(cache=True, nogil=True)
def _mlp(weights, biases, acts, x):
    """A network at one input x: layer by layer acc[o] = sum_i x[i] w[i, o] (in order of i) + b[o], then the
    activation; its first output."""
    h = x
    for layer in range(len(weights)):
        w, b = weights[layer], biases[layer]
        n_in, n_out = w.shape
        acc = np.zeros(n_out)
        for i in range(n_in):
            hi = h[i]
            for o in range(n_out):
                acc[o] += hi * w[i, o]
        code = acts[layer]
        for o in range(n_out):
            v = acc[o] + b[o]
            if code == 0:
                v = v if v > 0.0 else 0.0
            elif code == 1:
                v = math.tanh(v)
            acc[o] = v
        h = acc
    return h[0]


@numba.njit(cache=True, nogil=True)
def _forward(weights, biases, acts, critic_weights, critic_biases, critic_acts, n_turns, x, low, high):
    """The action at one observation x. The actor's tanh output t; with ``n_turns`` >= 2, the critic is
    evaluated at [x, c] for c = t and for n_turns values evenly spread over [-1, 1] (the scaled turns the
    critic was trained on), and the first c of the largest value is taken (ties: the actor's own). The action
    low + (c + 1) / 2 (high - low)."""
    c = _mlp(weights, biases, acts, x)
    if n_turns >= 2:
        n = x.shape[0]
        xc = np.empty(n + 1)
        for i in range(n):
            xc[i] = x[i]
        xc[n] = c
        best_q, best_c = _mlp(critic_weights, critic_biases, critic_acts, xc), c
        for j in range(n_turns):
            turn = -1.0 + 2.0 * j / (n_turns - 1)
            xc[n] = turn
            q = _mlp(critic_weights, critic_biases, critic_acts, xc)
            if q > best_q:
                best_q, best_c = q, turn
        c = best_c
    return low + (c + 1.0) / 2.0 * (high - low)


@numba.njit(cache=True, nogil=True)
def forward_batch(weights, biases, acts, critic_weights, critic_biases, critic_acts, n_turns, obs, low, high):
    """The action at every row of obs (N, inputs), float64."""
    out = np.empty(obs.shape[0])
    for n in range(obs.shape[0]):
        out[n] = _forward(weights, biases, acts, critic_weights, critic_biases, critic_acts, n_turns,
                          obs[n].astype(np.float64), low, high)
    return out


@numba.njit(cache=True, nogil=True)
def observe(code, x, y, phi, mid_x, half_x, mid_y, half_y, goal, centers, radii, step_length, out):
    """The network's input at one state, layout ``code`` (the position in
    :data:`nogo.rl.observation.OBSERVATIONS`), into out, each value rounded to float32."""
    c, s = math.cos(phi), math.sin(phi)
    if code == 3:
        _observe_nearest(x, y, c, s, mid_x, half_x, mid_y, half_y, goal, centers, radii, step_length, out)
        return
    out[0] = np.float64(np.float32((x - mid_x) / half_x))
    out[1] = np.float64(np.float32((y - mid_y) / half_y))
    out[2] = np.float64(np.float32(phi / math.pi))
    if code >= 1:
        gx, gy = goal[0] - x, goal[1] - y
        d = math.hypot(gx, gy)
        out[3] = np.float64(np.float32(d / max(half_x, half_y)))
        out[4], out[5] = (np.float64(np.float32((gx * c + gy * s) / d)),
                          np.float64(np.float32((gy * c - gx * s) / d))) if d > 0.0 else (1.0, 0.0)
        for j in range(centers.shape[0]):
            vx, vy = centers[j, 0] - x, centers[j, 1] - y
            d = math.hypot(vx, vy)
            gap = max(d - radii[j], 0.0)
            out[6 + 3 * j] = np.float64(np.float32(step_length / (step_length + gap)))
            if d > 0.0:
                out[7 + 3 * j] = np.float64(np.float32((vx * c + vy * s) / d))
                out[8 + 3 * j] = np.float64(np.float32((vy * c - vx * s) / d))
            else:
                out[7 + 3 * j], out[8 + 3 * j] = 1.0, 0.0
    if code == 2:
        _observe_sides(x, y, c, s, mid_x, half_x, mid_y, half_y, step_length, out, 6 + 3 * centers.shape[0])


@numba.njit(cache=True, nogil=True)
def _observe_sides(x, y, c, s, mid_x, half_x, mid_y, half_y, step_length, out, k):
    """The bounds' four sides (east, north, west, south) as the zones are seen: nearness, bearing; from out[k]."""
    gaps = (mid_x + half_x - x, mid_y + half_y - y, x - (mid_x - half_x), y - (mid_y - half_y))
    normals = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))  # outward
    for j in range(4):
        nx, ny = normals[j]
        out[k + 3 * j] = np.float64(np.float32(step_length / (step_length + max(gaps[j], 0.0))))
        out[k + 1 + 3 * j] = np.float64(np.float32(nx * c + ny * s))
        out[k + 2 + 3 * j] = np.float64(np.float32(ny * c - nx * s))


@numba.njit(cache=True, nogil=True)
def _observe_nearest(x, y, c, s, mid_x, half_x, mid_y, half_y, goal, centers, radii, step_length, out):
    """The ``nearest`` layout: the goal (distance over the larger half-width, bearing), then the
    :data:`nogo.rl.observation.NEAREST` zones of nearest edge, nearest first (mask 1, nearness, bearing of the
    centre, radius over the larger half-width; a missing one all 0), then the bounds' sides."""
    scale = max(half_x, half_y)
    gx, gy = goal[0] - x, goal[1] - y
    d = math.hypot(gx, gy)
    out[0] = np.float64(np.float32(d / scale))
    out[1], out[2] = (np.float64(np.float32((gx * c + gy * s) / d)),
                      np.float64(np.float32((gy * c - gx * s) / d))) if d > 0.0 else (1.0, 0.0)
    m = centers.shape[0]
    gaps = np.empty(m)
    for j in range(m):
        gaps[j] = max(math.hypot(centers[j, 0] - x, centers[j, 1] - y) - radii[j], 0.0)
    order = np.argsort(gaps, kind="mergesort")  # nearest first, ties in the scenario's order
    for k in range(NEAREST):
        base = 3 + 5 * k
        if k >= m:
            for i in range(5):
                out[base + i] = 0.0
            continue
        j = order[k]
        vx, vy = centers[j, 0] - x, centers[j, 1] - y
        dj = math.hypot(vx, vy)
        out[base] = 1.0
        out[base + 1] = np.float64(np.float32(step_length / (step_length + gaps[j])))
        out[base + 2], out[base + 3] = (np.float64(np.float32((vx * c + vy * s) / dj)),
                                        np.float64(np.float32((vy * c - vx * s) / dj))) if dj > 0.0 else (1.0, 0.0)
        out[base + 4] = np.float64(np.float32(radii[j] / scale))
    _observe_sides(x, y, c, s, mid_x, half_x, mid_y, half_y, step_length, out, 3 + 5 * NEAREST)


@numba.njit(cache=True, nogil=True)
def observe_batch(code, pos, phi, n_obs, mid_x, half_x, mid_y, half_y, goal, centers, radii, step_length):
    """:func:`observe` at every state: (N, n_obs) float32."""
    out = np.empty((pos.shape[0], n_obs), dtype=np.float32)
    row = np.empty(n_obs)
    for n in range(pos.shape[0]):
        observe(code, pos[n, 0], pos[n, 1], phi[n], mid_x, half_x, mid_y, half_y, goal, centers, radii,
                step_length, row)
        for i in range(n_obs):
            out[n, i] = np.float32(row[i])
    return out


@numba.njit(cache=True, nogil=True)
def closed_loop(weights, biases, acts, critic_weights, critic_biases, critic_acts, n_turns, low, high, pos0, phi0,
                n_steps, obs_code, n_obs, mid_x, half_x, mid_y, half_y, max_turn, step_length, centers, radii,
                inner_radii, goal, goal_inner, x0, x1, y0, y1):
    """Roll the policy (:func:`_forward`) out from every start for up to n_steps: positions (N, n_steps + 1,
    2), actions (N, n_steps), the steps computed per start and the computed segments
    (:func:`computed_segments`). A start stops early only where its last point lies surely inside a zone or
    the goal's neighbourhood, or outside the bounds (``inner_radii``, ``goal_inner`` and the bounds leave a
    margin over the judge's tolerance), so the judge finds its event on a computed segment."""
    n = pos0.shape[0]
    positions = np.full((n, n_steps + 1, 2), np.nan)
    actions = np.zeros((n, n_steps))
    computed = np.zeros(n, dtype=np.int64)
    obs = np.empty(n_obs)
    for s in range(n):
        x, y, phi = pos0[s, 0], pos0[s, 1], phi0[s]
        positions[s, 0, 0], positions[s, 0, 1] = x, y
        for k in range(n_steps):
            observe(obs_code, x, y, phi, mid_x, half_x, mid_y, half_y, goal, centers, radii, step_length, obs)
            a = _forward(weights, biases, acts, critic_weights, critic_biases, critic_acts, n_turns, obs, low, high)
            a = min(max(a, -max_turn), max_turn)
            p = phi + a
            x = x + step_length * math.cos(p)
            y = y + step_length * math.sin(p)
            phi = (p + math.pi) % (2.0 * math.pi) - math.pi
            positions[s, k + 1, 0], positions[s, k + 1, 1] = x, y
            actions[s, k] = a
            computed[s] = k + 1
            done = math.hypot(x - goal[0], y - goal[1]) < goal_inner or x < x0 or x > x1 or y < y0 or y > y1
            for j in range(centers.shape[0]):
                if math.hypot(x - centers[j, 0], y - centers[j, 1]) < inner_radii[j]:
                    done = True
            if done:
                break
    p0, p1 = computed_segments(positions, computed)
    return positions, actions, computed, p0, p1


@numba.njit(cache=True, nogil=True)
def computed_segments(positions, computed):
    """The computed segments of every start, start by start and in order: their ends p0, p1, each (S, 2)."""
    total = 0
    for s in range(computed.shape[0]):
        total += computed[s]
    p0, p1 = np.empty((total, 2)), np.empty((total, 2))
    i = 0
    for s in range(computed.shape[0]):
        for k in range(computed[s]):
            p0[i, 0], p0[i, 1] = positions[s, k, 0], positions[s, k, 1]
            p1[i, 0], p1[i, 1] = positions[s, k + 1, 0], positions[s, k + 1, 1]
            i += 1
    return p0, p1


@numba.njit(cache=True, nogil=True)
def end_at_first_event(positions, actions, computed, code, event_t):
    """Each start's episode cut at the first judged event among its computed segments (``code``, ``event_t``
    in the order of :func:`computed_segments`): steps, event index (-1: none) and where along the step; the
    positions after the end become nan and the actions 0, in place."""
    n = computed.shape[0]
    steps, events, t = computed.copy(), np.full(n, -1), np.zeros(n)
    i = 0
    for s in range(n):
        for k in range(computed[s]):
            if events[s] < 0 and code[i] >= 0:
                steps[s], events[s], t[s] = k + 1, code[i], event_t[i]
            i += 1
        for k in range(steps[s], actions.shape[1]):
            actions[s, k] = 0.0
            positions[s, k + 1, 0], positions[s, k + 1, 1] = np.nan, np.nan
    return steps, events, t
