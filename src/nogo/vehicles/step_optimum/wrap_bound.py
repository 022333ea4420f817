"""The wrap bound: no path of the step vehicle of at most n steps reaches the goal's neighbourhood, proven from
the few steps that must go round one zone (:func:`wrap_refutes`), by branch and bound over the window's
parameters.

The derivation: the docs site, `derivations/wrap-bound.md`."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nogo.scenario import Scenario
from nogo.vehicles.step import initial_heading
from nogo.vehicles.step_optimum.intervals import (
    _angles,
    _gradient,
    _IVec,
    _point,
    _radii,
    _total,
    _unit,
    _unit_and_normal,
)
from nogo.vehicles.step_optimum.window import (
    CHUNK,
    SAMPLES,
    WINDOWS,
    _clearances,
    _f,
    _links,
    _value,
    _vertices,
    _Window,
    _window,
)


def _search(w: _Window, budget: int) -> tuple[bool | None, int]:
    """Branch and bound over the window's parameters: (True, boxes) proven, (False, boxes) where a window clear
    of the zone has F <= 0 (the bound cannot show it), (None, boxes) out of budget."""
    lo, hi = w.root
    scale = hi - lo
    used, stack = 0, [(lo[None], hi[None])]
    while stack:  # depth first, CHUNK boxes at a time: the open boxes stay few whatever the budget
        lo, hi = stack.pop()
        if len(lo) > CHUNK:
            stack.append((lo[CHUNK:], hi[CHUNK:]))
            lo, hi = lo[:CHUNK], hi[:CHUNK]
        used += len(lo)
        if used > budget:
            return None, used
        bound, inside, contribution = _bounds(w, lo, hi)
        keep = (bound <= 0) & ~inside
        if np.any(_value(w, ((lo + hi) / 2)[keep], clear=True) <= 0):  # (elsewhere F(c) >= bound > 0)
            return False, used
        lo, hi, contribution = lo[keep], hi[keep], contribution[keep]
        if not len(lo):
            continue
        rows = np.arange(len(lo))
        j = np.where(np.isfinite(bound[keep]), np.argmax(contribution, axis=1), np.argmax((hi - lo) / scale, axis=1))
        cut = (lo[rows, j] + hi[rows, j]) / 2
        lo2, hi2 = lo.copy(), hi.copy()
        hi[rows, j] = cut
        lo2[rows, j] = cut
        stack.append((np.vstack([lo, lo2]), np.vstack([hi, hi2])))
    return True, used


@dataclass
class _Chain:
    """Enclosures over boxes of window parameters: each link's direction e_j and its derivative de_j (by
    link), the vertices v_0 ... v_m and the outward unit n at the crossing link's end (the derivative of
    every vertex in r)."""

    e: dict
    de: dict
    vert: list
    normal: _IVec


def _chain(w: _Window, lo: np.ndarray, hi: np.ndarray) -> _Chain:
    """The window's links and vertices enclosed over the boxes [lo, hi]."""
    m, h, L = w.m, w.h, w.length
    after, before = _links(m)
    column = w.column
    psi = {h: (lo[:, 0] + lo[:, 2] + math.pi / 2, hi[:, 0] + hi[:, 2] + math.pi / 2)}  # the headings' intervals
    for link in after:
        j = column[link]
        psi[link] = (psi[link - 1][0] + lo[:, j], psi[link - 1][1] + hi[:, j])
    for link in before:
        j = column[link]
        psi[link] = (psi[link + 1][0] - hi[:, j], psi[link + 1][1] - lo[:, j])
    e, de = {}, {}
    for link in range(m):
        e[link], de[link] = _unit_and_normal(*psi[link])
    normal = _unit(lo[:, 0], hi[:, 0])
    vert = [None] * (m + 1)
    vert[h + 1] = normal.times(lo[:, 1], hi[:, 1])
    for link in range(h + 1, m):
        vert[link + 1] = vert[link] + e[link].scaled(L)
    for link in range(h, -1, -1):
        vert[link] = vert[link + 1] - e[link].scaled(L)
    return _Chain(e, de, vert, normal)


def _bounds(w: _Window, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For boxes [lo, hi] of the window's parameters: a lower bound of F over the windows clear of the zone in
    each (-inf where none is computed), whether every window in it enters the zone, and each parameter's share
    of the bound's slack (where to split)."""
    m, h, L, R = w.m, w.h, w.length, w.radius
    after, before = _links(m)
    c = (lo + hi) / 2
    n_box = len(lo)
    chain = _chain(w, lo, hi)
    e, de, vert = chain.e, chain.de, chain.vert
    zeros = np.zeros(n_box)
    # a link certainly inside the zone somewhere: every window in the box enters it
    inside = np.zeros(n_box, dtype=bool)
    for link in range(m):
        for t in SAMPLES:  # from the vertex nearer the crossing link's end, whose enclosure is tighter
            point = (vert[link] + e[link].scaled(t * L) if link > h
                     else vert[link + 1] - e[link].scaled((1 - t) * L))
            inside |= np.hypot(np.maximum(-point.xlo, point.xhi), np.maximum(-point.ylo, point.yhi)) < R
    # F's partial derivatives, enclosed: grad geo at v_0 (from the start) and at v_m (to the goal); in theta
    # the window turns about the zone's centre, which moves geo by +R and -R where both wrap: exactly 0
    if w.lead is None:
        start = _point(w.start, n_box)
    else:  # from the first link's end, whose turn moves it along its arc of radius L round the start
        k = m + 2
        e_first, de_first = _unit_and_normal(w.lead + lo[:, k], w.lead + hi[:, k])
        start = _point(w.start, n_box) + e_first.scaled(L)
        g_first = _gradient(vert[0], R, start)[0]  # geo's gradient in its start: the path from v_0 arriving
    g0, spin0 = _gradient(start, R, vert[0])
    gm, spinm = _gradient(_point(w.goal, n_box), R, vert[m])
    zero = _IVec(zeros, zeros, zeros, zeros)

    def total(vecs):
        return _total(vecs, n_box)

    columns = [(chain.normal, chain.normal),
               (zero - total(de[q] for q in range(h + 1)).scaled(L),
                total(de[q] for q in range(h + 1, m)).scaled(L))]
    for link in after:
        columns.append((zero, total(de[q] for q in range(link, m)).scaled(L)))
    for link in before:
        columns.append((total(de[q] for q in range(link + 1)).scaled(L), zero))
    width = hi - lo
    grad = [(spin0[0] + spinm[0], spin0[1] + spinm[1])]
    for j0, jm in columns:
        a, b = g0.dot(j0), gm.dot(jm)
        grad.append((a[0] + b[0], a[1] + b[1]))
    if w.lead is not None:
        grad.append(g_first.dot(de_first.scaled(L)))
    contribution = np.column_stack([np.maximum(-d_lo, d_hi) for d_lo, d_hi in grad]) * width / 2
    point, loss = _baumann(grad, lo, hi)
    bound = _value(w, point) - loss  # (F at Baumann's point: the lead's turn in it too)
    # the links' clearances c_j = |w_j| - R at the point w_j of each closest to the zone at the box's centre
    centre = _vertices(w, c)
    fractions = _closest_fractions(centre)
    at_centre = _clearances(w, centre, fractions)
    dc = _clearance_columns(w, fractions, chain, lo, hi)
    for j in range(m):  # every window in the box has w_j inside the zone
        inside |= at_centre[:, j] + sum(np.maximum(-d_lo, d_hi) * width[:, k] / 2
                                        for k, (d_lo, d_hi) in enumerate(dc[j])) < 0
    deep = (_radii(vert[0])[0] < R / 2) | (_radii(vert[m])[0] < R / 2) | \
        (_radii(start)[0] < R / 2)  # the extension's gradient bound
    bound = np.where(deep, -np.inf, bound)
    # the Lagrangian, for the boxes left open
    rows = np.flatnonzero((bound <= 0) & ~inside & ~deep)
    grad, dc = [(a[rows], b[rows]) for a, b in grad], [[(a[rows], b[rows]) for a, b in col] for col in dc]
    lam = _multipliers(grad, dc, at_centre[rows], width[rows])
    grad_l = [(d_lo - sum(lam[:, j] * dc[j][k][1] for j in range(m)),
               d_hi - sum(lam[:, j] * dc[j][k][0] for j in range(m))) for k, (d_lo, d_hi) in enumerate(grad)]
    point, loss = _baumann(grad_l, lo[rows], hi[rows])
    vert_l = _vertices(w, point)
    lagrangian = _f(w, point, vert_l) - (lam * _clearances(w, vert_l, fractions[rows])).sum(1) - loss
    bound[rows] = np.maximum(bound[rows], lagrangian)
    if m >= 4:  # the inner window, without the first and the last link: F >= its F at clear windows
        rows = np.flatnonzero((bound <= 0) & ~inside & ~deep)
        sub = [0, 1, 2] + [w.column[link] for link in range(h + 1, m - 1)] + \
            [w.column[link] for link in range(h - 1, 0, -1)] + ([m + 2] if w.lead is not None else [])
        inner_bound, inner_inside, _ = _bounds(replace(w, m=m - 2), lo[rows][:, sub], hi[rows][:, sub])
        bound[rows] = np.maximum(bound[rows], inner_bound)
        inside[rows] |= inner_inside
    return bound, inside, contribution


def _baumann(grad: list, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean value form's expansion point p in each box and the most its linear part can take off the
    value there, given enclosures [a_k, b_k] of the partial derivatives (widened to hold 0): Baumann's point
    p_k = lo_k + (-a_k) (hi_k - lo_k) / (b_k - a_k), where min over the box of D (x_k - p_k), D in [a_k, b_k],
    is b_k (lo_k - p_k) = a_k (hi_k - p_k); the low face where the function rises over the box, the high one
    where it falls."""
    width = hi - lo
    point, loss = lo.copy(), np.zeros(len(lo))
    for k, (d_lo, d_hi) in enumerate(grad):
        d_lo, d_hi = np.minimum(d_lo, 0.0), np.maximum(d_hi, 0.0)
        span = d_hi - d_lo
        ok = span > 0
        t = np.where(ok, -d_lo / np.where(ok, span, 1.0), 0.5)
        point[:, k] = lo[:, k] + t * width[:, k]
        loss += np.where(ok, d_hi * t * width[:, k], 0.0)
    return point, loss


def _closest_fractions(vert: list[np.ndarray]) -> np.ndarray:
    """For each link of each window (N, m), given its vertices, the fraction along it of its point closest to
    the zone's centre."""
    out = []
    for j in range(len(vert) - 1):
        p, d = vert[j], vert[j + 1] - vert[j]
        out.append(np.clip(-(p * d).sum(1) / (d * d).sum(1), 0.0, 1.0))
    return np.column_stack(out)


def _clearance_columns(w: _Window, fractions: np.ndarray, chain: _Chain, lo: np.ndarray,
                       hi: np.ndarray) -> list[list[tuple]]:
    """Enclosures over the boxes of the partial derivatives of c_j = |w_j| - R, w_j the point a fraction t_j
    along link j: dc_j / dx_k = (w_j / |w_j|) . dw_j / dx_k, [j][k] -> (lo, hi). In theta every point turns
    about the zone's centre, so |w_j| does not change (exactly 0); in r every point moves along n; psi turns
    the window about the crossing link's end A = v_{h+1}, where w_j - A = L sum_{h<q<j} e_q + t L e_j after
    it and -L sum_{j<q<=h} e_q - (1 - t) L e_j up to it. A turn of a link a after the crossing one turns the
    links from a on, of a link b before it those up to b."""
    m, h, L = w.m, w.h, w.length
    e, de, vert = chain.e, chain.de, chain.vert
    zero = _total((), len(lo))

    def legs(qs):
        return _total((de[q] for q in qs), len(lo)).scaled(L)

    out = []
    for j in range(m):
        t = fractions[:, j]
        if j > h:
            wj = vert[j] + e[j].times(t * L, t * L)
            d_psi = legs(range(h + 1, j)) + de[j].times(t * L, t * L)
        else:
            wj = vert[j + 1] - e[j].times((1 - t) * L, (1 - t) * L)
            d_psi = zero - legs(range(j + 1, h + 1)) - de[j].times((1 - t) * L, (1 - t) * L)
        cols = [chain.normal, d_psi] + [zero] * (m - 1)
        for link, k in w.column.items():
            if h < link <= j:
                cols[k - 1] = legs(range(link, j)) + de[j].times(t * L, t * L)
            elif j <= link < h:
                cols[k - 1] = legs(range(j + 1, link + 1)) + de[j].times((1 - t) * L, (1 - t) * L)
        unit = _unit(*_angles((0.0, 0.0), wj)[:2])
        none = [(np.zeros(len(lo)), np.zeros(len(lo)))]
        out.append(none + [unit.dot(col) for col in cols] + none * (w.lead is not None))  # (the lead: 0)
    return out


def _multipliers(grad: list, dc: list, at_centre: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Lagrange multipliers lambda >= 0 (N, m) for the links whose zone edge may cross the box: the least
    squares fit of F's gradient at the box's centre by the clearances' gradients (midpoints of the
    enclosures, in units of the box's widths), negative ones dropped (three passes). Any lambda >= 0 gives a
    valid bound; these make F - lambda . c flat to first order at a minimum of F on the zone's edge (the
    Karush-Kuhn-Tucker multipliers)."""
    m = len(dc)
    g_f = np.column_stack([(a + b) / 2 for a, b in grad]) * width
    g_c = np.stack([np.column_stack([(a + b) / 2 for a, b in dc[j]]) * width for j in range(m)], axis=1)
    near = np.abs(at_centre) <= np.abs(g_c).sum(2)  # twice the clearance's linear change over the box
    gram, rhs = np.einsum("nik,njk->nij", g_c, g_c), np.einsum("nik,nk->ni", g_c, g_f)
    eye = np.eye(m)
    ridge = 1e-9 * (np.trace(gram, axis1=1, axis2=2) + 1e-300)[:, None, None] * eye  # two links may share a point
    lam = np.zeros_like(at_centre)
    for _ in range(3):
        pair = near[:, :, None] & near[:, None, :]
        system = np.where(pair, gram, 0.0) + np.where(near, 0.0, 1.0)[:, :, None] * eye + ridge
        lam = np.linalg.solve(system, np.where(near, rhs, 0.0)[..., None])[..., 0]
        near &= lam >= 0
    return np.where(near & np.isfinite(lam), np.maximum(lam, 0.0), 0.0)


def wrap_refutes(scenario: Scenario, start, n_steps: int, budget: int,
                 windows: tuple[int, ...] = WINDOWS) -> tuple[bool, int]:
    """Whether no path of at most ``n_steps`` steps from ``start`` reaches the neighbourhood, proven by a
    window of one of the sizes ``windows`` (links) round one of the zones (module docstring), and the boxes
    examined (at most about ``budget``, all windows together). Each size alone first, then, where it cannot
    show it, with the path's first link from the start heading (the scenario's rule at ``start``)."""
    used = 0
    heading = initial_heading(scenario, np.asarray(start, dtype=float))
    for m in windows:
        for zone in scenario.zones:
            for lead in (None, heading):  # with the first link too where the window alone cannot show it
                w = _window(scenario, start, zone, n_steps, m, lead)
                if w is None or used >= budget:
                    break
                proven, k = _search(w, budget - used)
                used += k
                if proven or proven is None:  # proven, or out of budget
                    return bool(proven), used
    return False, used
