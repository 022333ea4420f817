"""Figures. The only module that imports matplotlib; functions return a Figure and never show or save it."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from nogo.envs.reward import RewardConfig, field_reward
from nogo.errors import NogoError
from nogo.result import Plan
from nogo.scenario import Scenario, replace_unchecked
from nogo.zone import Zone

COLORS = {"exact": "black", "ps": "tab:blue", "ddpg": "tab:orange", "pursuit": "tab:purple", "ddpg+ps": "tab:green"}


def draw_scenario(ax, scenario: Scenario, start: bool = True) -> None:
    """Zones (red discs), the goal and its neighbourhood, the start and the bounds on ``ax``."""
    (x0, x1), (y0, y1) = scenario.bounds
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls=":", color="grey", lw=0.8))
    for z in scenario.zones:
        ax.add_patch(Circle(z.center, z.radius, color="tab:red", alpha=0.35, lw=0))
        ax.add_patch(Circle(z.center, z.radius, fill=False, color="tab:red", lw=1.2))
    ax.add_patch(Circle(scenario.goal, scenario.goal_radius, fill=False, ls="--", color="tab:green", lw=1))
    ax.plot(*scenario.goal, marker="*", ms=14, color="tab:green", ls="", label="goal")
    if start:
        ax.plot(*scenario.start, marker="o", ms=7, color="tab:purple", ls="", label="start")
    pad = 0.05 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")


def plot_plans(scenario: Scenario, plans: Sequence[Plan], title: str | None = None) -> Figure:
    """The scenario with one or more planned paths, each labelled with its method and travel time."""
    fig = Figure(figsize=(6.4, 6.0), layout="constrained")
    ax = fig.add_subplot()
    draw_scenario(ax, scenario)
    for p in plans:
        pts = np.asarray(p.points)
        outcome = f"{p.travel_time:.4f} s" if p.success else p.reason
        ax.plot(pts[:, 0], pts[:, 1], lw=1.8, color=COLORS.get(p.method), label=f"{p.method}: {outcome}")
        ax.plot(pts[0, 0], pts[0, 1], marker="o", ms=4, color=COLORS.get(p.method, "grey"))
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"{scenario.name}: start {tuple(scenario.start)}")
    return fig


def plot_reward_heatmap(scenario: Scenario, reward: RewardConfig | None = None, n: int = 241) -> Figure:
    """The paper's Fig. 2: the reward of eq. (8) over the plane with w3 = 0."""
    reward = reward or RewardConfig()
    (x0, x1), (y0, y1) = scenario.bounds
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)
    gx, gy = np.meshgrid(xs, ys)
    values = field_reward(reward, scenario, np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(gx, gy, values, cmap="viridis", shading="auto")
    fig.colorbar(mesh, ax=ax, label="reward  w1 N(P, Pf) - w2 N(P, O)")
    for z in scenario.zones:
        ax.add_patch(Circle(z.center, z.radius, fill=False, color="white", lw=1.2))
    ax.plot(*scenario.goal, marker="*", ms=12, color="white", ls="")
    ax.set_aspect("equal")
    ax.set_title(f"Reward heat map, w1={reward.w1:g}, w2={reward.w2:g}, w3=0")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix), creating the folder."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi)
    except OSError as exc:
        raise NogoError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    except ValueError as exc:  # matplotlib: an image type it cannot write
        raise NogoError(f"cannot write {str(path)!r}: {exc}") from None
    return path


def plot_episode(scenario: Scenario, plan: Plan, title: str | None = None) -> Figure:
    """The paper's Figs. 3-4 for one rollout: (a) the path, (b) instant reward per step, (c) action per step."""
    fig = Figure(figsize=(12.0, 4.2), layout="constrained")
    ax_path, ax_reward, ax_action = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1.2, 1, 1]})
    draw_scenario(ax_path, scenario)
    pts = np.asarray(plan.points)
    ax_path.plot(pts[:, 0], pts[:, 1], "-o", ms=3, lw=1.5, color=COLORS.get(plan.method, "tab:orange"))
    outcome = f"{plan.details.get('steps', len(pts) - 1)} steps, {plan.travel_time:.2f} s" if plan.success \
        else plan.reason
    ax_path.set_title(f"(a) path: {outcome}")
    steps = np.arange(1, len(plan.details.get("rewards", [])) + 1)
    ax_reward.bar(steps, plan.details.get("rewards", []), color="tab:green")
    ax_reward.set_title("(b) instant reward")
    ax_reward.set_xlabel("step")
    ax_action.bar(steps, np.degrees(plan.details.get("actions", [])), color="tab:blue")
    ax_action.set_title("(c) action (heading change)")
    ax_action.set_xlabel("step")
    ax_action.set_ylabel("degrees")
    if title:
        fig.suptitle(title)
    return fig


def _grid_image(ax, scenario: Scenario, result, values: np.ndarray, **kw):
    xs, ys = result.xs, result.ys
    half = (xs[1] - xs[0]) / 2 if len(xs) > 1 else 1.0
    extent = (xs[0] - half, xs[-1] + half, ys[0] - half, ys[-1] + half)
    img = ax.imshow(values, origin="lower", extent=extent, interpolation="nearest", **kw)
    for z in scenario.zones:
        ax.add_patch(Circle(z.center, z.radius, fill=False, color="tab:red", lw=1.5))
    ax.add_patch(Circle(scenario.goal, scenario.goal_radius, fill=False, ls="--", color="white", lw=1))
    ax.plot(*scenario.goal, marker="*", ms=12, color="white", ls="")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return img


def plot_feasibility(scenario: Scenario, result, title: str | None = None) -> Figure:
    """The paper's Figs. 5-6: starts from which the planner reaches the goal in yellow, the others dark."""
    from matplotlib.colors import ListedColormap
    fig = Figure(figsize=(5.8, 5.4), layout="constrained")
    ax = fig.add_subplot()
    ok = result.grid("success")
    _grid_image(ax, scenario, result, ok, cmap=ListedColormap(["#2c1e5e", "#f6e620"]), vmin=0, vmax=1)
    ax.set_title(title or f"{result.spec.method}: feasible from {np.nanmean(ok) * 100:.1f} % of the starts")
    return fig


def plot_classes(scenario: Scenario, result, title: str | None = None) -> Figure:
    """The vehicle reference's map: feasible (a path) in yellow, infeasible (proven) dark, unknown in grey."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    code = {"infeasible": 0.0, "unknown": 1.0, "feasible": 2.0}
    grid = np.full((len(result.xs), len(result.xs)), np.nan)
    for r in result.rows:
        grid[r.iy, r.ix] = code.get(r.class_, np.nan)
    fig = Figure(figsize=(5.8, 5.4), layout="constrained")
    ax = fig.add_subplot()
    colours = ["#2c1e5e", "#9a9a9a", "#f6e620"]
    _grid_image(ax, scenario, result, grid, cmap=ListedColormap(colours), vmin=0, vmax=2)
    counts = {k: sum(r.class_ == k for r in result.rows) for k in code}
    ax.legend(handles=[Patch(color=colours[int(v)], label=f"{k} ({counts[k]})") for k, v in code.items()],
              loc="lower left", fontsize=8)
    ax.set_title(title or "the step vehicle: feasible, infeasible (proven), unknown")
    return fig


def plot_gap_map(scenario: Scenario, result, title: str | None = None) -> Figure:
    """Gap in travel time to the exact optimum at every feasible start, percent."""
    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax = fig.add_subplot()
    gap = result.grid("gap") * 100
    gap[result.grid("success") != 1] = np.nan
    img = _grid_image(ax, scenario, result, gap, cmap="magma")
    fig.colorbar(img, ax=ax, label="gap to the exact optimum, %")
    ax.set_title(title or f"{result.spec.method}: median gap {np.nanmedian(gap):.3f} %")
    return fig


def plot_heading_panels(scenario: Scenario, maps) -> Figure:
    """A map over headings (:class:`nogo.maps.headings.HeadingMaps`), one panel per heading: starts the
    method reaches in yellow, the others dark, starts the vehicle proves infeasible in grey; the arrow is the
    start heading, the title the share of the vehicle-feasible starts reached."""
    from matplotlib.colors import ListedColormap
    n = len(maps.maps)
    cols = int(np.ceil(np.sqrt(n)))
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(2.6 * cols, 2.6 * rows + 0.4), layout="constrained")
    for k, (result, reference, summary) in enumerate(zip(maps.maps, maps.references, maps.summaries, strict=False)):
        ax = fig.add_subplot(rows, cols, k + 1)
        grid = result.grid("success")
        for r in reference.rows:
            if r.class_ == "infeasible":
                grid[r.iy, r.ix] = 0.5
        _grid_image(ax, scenario, result, grid, cmap=ListedColormap(["#2c1e5e", "#9a9a9a", "#f6e620"]),
                    vmin=0, vmax=1)
        x0, x1, y1 = result.xs[0], result.xs[-1], result.ys[-1]
        size = 0.1 * (x1 - x0)
        cx, cy = x0 + 1.3 * size, y1 - 1.3 * size
        ax.annotate("", xy=(cx + size * np.cos(summary.heading), cy + size * np.sin(summary.heading)),
                    xytext=(cx, cy), arrowprops={"arrowstyle": "->", "color": "white", "lw": 1.5})
        ax.set_title(f"{np.degrees(summary.heading):.1f} deg: {summary.share * 100:.1f} %", fontsize=9)
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize=6)
    fig.suptitle(f"{maps.spec.method} over {n} start headings (arrows)\nreached: yellow; not reached: dark; "
                 "infeasible for the vehicle: grey", fontsize=10)
    return fig


def plot_heading_summary(scenario: Scenario, maps) -> Figure:
    """A map over headings in two panels: per start, the headings from which the method reaches the goal;
    per heading, the share of the grid the vehicle can reach and the share of that the method reaches."""
    n = len(maps.maps)
    fig = Figure(figsize=(11.5, 4.8), layout="constrained")
    ax = fig.add_subplot(1, 2, 1)
    img = _grid_image(ax, scenario, maps.maps[0], maps.grid_count(), cmap="viridis", vmin=0, vmax=n)
    fig.colorbar(img, ax=ax, label=f"headings reached (of {n})")
    ax.set_title(f"{maps.spec.method}: {maps.share * 100:.2f} % of the vehicle-feasible (start, heading) pairs")
    ax = fig.add_subplot(1, 2, 2)
    deg = np.degrees([s.heading for s in maps.summaries])
    order = np.argsort(deg)
    feasible = np.array([s.feasible / s.starts for s in maps.summaries]) * 100
    share = np.array([s.share for s in maps.summaries]) * 100
    ax.plot(deg[order], feasible[order], "o-", color="black", label="vehicle-feasible share of the grid")
    ax.plot(deg[order], share[order], "s-", color="tab:orange", label=f"{maps.spec.method}: share of those reached")
    ax.set_xlabel("start heading, degrees")
    ax.set_ylabel("%")
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("per heading")
    return fig


def plot_examples(scenario: Scenario, plans: Sequence[Plan], title: str) -> Figure:
    """Several starts for one planner (the paper's Figs. 7-8): each path drawn, failures dashed."""
    fig = Figure(figsize=(6.0, 5.8), layout="constrained")
    ax = fig.add_subplot()
    draw_scenario(ax, scenario, start=False)
    for p in plans:
        pts = np.asarray(p.points)
        ax.plot(pts[:, 0], pts[:, 1], "-" if p.success else "--", lw=1.4, marker=".", ms=3,
                color="tab:blue" if p.success else "tab:grey")
        ax.plot(pts[0, 0], pts[0, 1], "o", ms=6, color="tab:purple")
    n_ok = sum(p.success for p in plans)
    ax.set_title(f"{title}: {n_ok} of {len(plans)} reach the goal")
    return fig


def plot_overlay(scenario: Scenario, plans: dict[str, Plan], title: str) -> Figure:
    """One start, every planner (label -> plan) overlaid, with travel times."""
    fig = Figure(figsize=(6.4, 6.0), layout="constrained")
    ax = fig.add_subplot()
    draw_scenario(ax, scenario)
    styles = ["-", "--", "-.", ":", "-"]
    for k, (label, p) in enumerate(plans.items()):
        pts = np.asarray(p.points)
        outcome = f"{p.travel_time:.3f} s" if p.success else p.reason
        ax.plot(pts[:, 0], pts[:, 1], styles[k % len(styles)], lw=1.8, label=f"{label}: {outcome}")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title)
    return fig


def plot_ps_models(scenario: Scenario, fixed: Plan, free: Plan) -> Figure:
    """The paper's Fig. 9: PS paths with |V| = speed (a) and |V| <= speed (b), with the speed along each."""
    fig = Figure(figsize=(12.0, 4.6), layout="constrained")
    ax_a, ax_b, ax_v = fig.subplots(1, 3)
    for ax, p, name in ((ax_a, fixed, "(a) |V| = speed"), (ax_b, free, "(b) |V| <= speed")):
        draw_scenario(ax, scenario)
        pts = np.asarray(p.points)
        ax.plot(pts[:, 0], pts[:, 1], lw=1.8, color="tab:blue")
        ax.set_title(f"{name}: {p.travel_time:.4f} s, {p.compute_seconds * 1e3:.0f} ms")
    for p, name in ((fixed, "fixed"), (free, "max")):
        t, pts = np.asarray(p.times), np.asarray(p.points)
        v = np.linalg.norm(np.diff(pts, axis=0), axis=1) / np.maximum(np.diff(t), 1e-12)
        ax_v.plot(t[1:], v, label=name)
    ax_v.set_xlabel("time, s")
    ax_v.set_ylabel("speed along the sampled path")
    ax_v.set_ylim(scenario.speed * 0.9, scenario.speed * 1.05)
    ax_v.legend()
    ax_v.set_title("speed")
    return fig


def plot_layout_scores(scores: Sequence) -> Figure:
    """Layouts side by side (:class:`nogo.report.held_out.LayoutScore`): the step vehicle's feasible starts the
    agent reached (green) and missed (red), the starts the vehicle cannot reach (grey)."""
    if not scores:
        raise NogoError("no layout to draw")
    fig = Figure(figsize=(4 * len(scores), 4.4))
    axes = fig.subplots(1, len(scores), squeeze=False)[0]
    for ax, s in zip(axes, scores, strict=True):
        draw_scenario(ax, s.scenario, start=False)
        feasible = np.array([c == "feasible" for c in s.classes], dtype=bool)
        for mask, color, label in ((feasible & s.agent_success, "tab:green", "reached"),
                                   (feasible & ~s.agent_success, "tab:red", "missed"),
                                   (~feasible, "lightgrey", "not feasible")):
            ax.plot(*s.points[mask].T, ls="", marker="o", ms=2.5, color=color, label=label)
        ax.set_title(f"{s.name}: {s.share() * 100:.1f} % of {s.feasible}", fontsize=9)
    axes[0].legend(loc="lower left", fontsize=7)
    fig.tight_layout()
    return fig


def plot_filmstrip(scenario: Scenario, runs: Sequence, frames: int = 4) -> Figure:
    """Closed-loop runs (:class:`nogo.simulation.Run`) as a strip of ``frames`` moments: at each, the zones
    that exist where they are then (their track so far dotted), and each run's path flown by then."""
    end = max(float(np.asarray(r.times)[-1]) for r in runs) if runs else 0.0
    fig = Figure(figsize=(3.4 * frames, 3.6), layout="constrained")
    for i, t in enumerate(np.linspace(0.0, end, frames)):
        ax = fig.add_subplot(1, frames, i + 1)
        draw_scenario(ax, replace_unchecked(scenario, zones=tuple(
            Zone(z.center_at(t), z.radius) for z in scenario.zones if z.appears_at <= t)))
        for z in scenario.zones:
            if z.velocity != (0.0, 0.0) and z.appears_at <= t:
                track = np.array([z.center_at(s) for s in np.linspace(z.appears_at, t, 20)])
                ax.plot(track[:, 0], track[:, 1], ls=":", color="tab:red", lw=0.8)
        for r in runs:
            times, pts = np.asarray(r.times), np.asarray(r.points)
            flown = pts[times <= t + 1e-9]
            outcome = f"{r.arrival_time:.2f} s" if r.success else r.reason
            ax.plot(flown[:, 0], flown[:, 1], lw=1.6, color=COLORS.get(r.method), label=f"{r.method}: {outcome}")
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        ax.set_xlabel("")
        ax.set_ylabel("")
    fig.axes[-1].legend(loc="lower right", fontsize=7)
    fig.suptitle(f"{scenario.name}: closed loop")
    return fig


def plot_success_by_speed(shares: dict[str, list], bins: Sequence[float]) -> Figure:
    """Each planner's share of the solvable scenarios reached, by the fastest zone's speed (a bin each)."""
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    middles = [(a + b) / 2 for a, b in pairwise(bins)]
    for method, values in shares.items():
        ys = [np.nan if v is None else 100 * v for v in values]
        ax.plot(middles, ys, marker="o", color=COLORS.get(method), label=method)
    ax.set_xlabel("fastest zone's speed / the vehicle's")
    ax.set_ylabel("reached, % of the solvable scenarios")
    ax.set_xticks(list(bins))
    ax.legend(loc="best", fontsize=8)
    ax.set_title("closed loop: success against the threats' speed")
    return fig
