"""Scenarios: the vehicle, the start, the goal and the circular no-go zones (paper, section "Training and testing").

A :class:`Scenario` is a frozen dataclass, validated on construction, so an invalid scenario cannot exist.
Load one from TOML with :func:`load_scenario` or take the built-in ``paper`` case with :func:`builtin_scenario`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from nogo.errors import NogoError, ScenarioError
from nogo.geometry import ZONE_TOLERANCE
from nogo.validation import check_whole
from nogo.zone import Point, Zone, zone_dict

MAX_MAGNITUDE = 1e8
"""Largest coordinate, radius, bound or step length accepted, length units. The judge decides entries to an
absolute tolerance of ``ZONE_TOLERANCE`` (1e-6) in float64, whose rounding is about 2e-16 times the
coordinates: at 1e8 that is 2e-8, still well inside the tolerance. Rescale a larger scenario (kilometres)."""
MIN_RADIUS = 1000 * ZONE_TOLERANCE
"""Smallest zone radius accepted (1e-3): a zone must be much larger than the judge's tolerance to be seen."""
MIN_STEP_LENGTH = 1000 * ZONE_TOLERANCE
"""Smallest step length speed * dt accepted (1e-3)."""
MAX_STEPS = 10_000
"""Largest ``max_steps`` accepted (rollout maps run twice that)."""
AUTO_HEADING = "auto"
"""``start_heading`` that starts along the first leg of the free vehicle's exact shortest path
(:func:`nogo.vehicles.step.initial_headings` resolves it per start)."""
MAX_FILE_BYTES = 1 << 20
"""Largest scenario file read (1 MiB; a real one is a few hundred bytes)."""


@dataclass(frozen=True)
class Scenario:
    """One path-planning problem; the defaults are the paper's case (its "Training and testing" section)."""

    name: str = "paper"
    """A label, shown in reports."""
    start: Point = (400.0, 400.0)
    """Start position [x, y], length units."""
    goal: Point = (-200.0, -400.0)
    """Destination P_f [x, y], length units."""
    speed: float = 200.0
    """Constant speed |V|, length units per second."""
    dt: float = 0.25
    """Time step T_s of the environment, seconds."""
    goal_radius: float = 50.0
    """Radius of the destination's neighbourhood, length units; default one step, speed * dt = 50."""
    max_steps: int = 24
    """Episode length in training (the paper's 24 steps)."""
    bounds: tuple[Point, Point] = ((-600.0, 600.0), (-600.0, 600.0))
    """((x_min, x_max), (y_min, y_max)); leaving it ends an episode as out_of_bounds."""
    zones: tuple[Zone, ...] = (Zone((0.0, 0.0), 240.0),)
    """The no-go zones; several are allowed and they may overlap."""
    max_turn: float = math.radians(30.0)
    """Largest heading change per step, radians (the action bound of the environment)."""
    start_heading: float | str | None = None
    """Initial heading, radians; None: the environment points at the goal and the optimiser leaves it free;
    ``"auto"`` (:data:`AUTO_HEADING`): along the first leg of the free vehicle's exact shortest path from the
    start (the paper's "smart initial heading"; every planner then starts along it)."""
    turn_radius: float | None = None
    """Smallest turn radius of the turn-limited vehicle, length units; None: speed * dt / (2 sin(max_turn / 2)),
    the circle through the corners of the step vehicle turning its most every step."""

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def turning_radius(self) -> float:
        """The turn-limited vehicle's turn radius: ``turn_radius``, or its default from the step vehicle."""
        if self.turn_radius is not None:
            return self.turn_radius
        return self.step_length / (2 * math.sin(self.max_turn / 2))

    @property
    def step_length(self) -> float:
        """Distance travelled in one environment step, T_s * |V|."""
        return self.speed * self.dt

    def with_start(self, x: float, y: float) -> Scenario:
        """The same scenario from another start (validated)."""
        return dataclasses.replace(self, start=(float(x), float(y)))

    def to_dict(self) -> dict[str, Any]:
        """A plain dict in the TOML layout (``zones`` as a list of tables)."""
        data = dataclasses.asdict(self)
        data["zones"] = [zone_dict(z) for z in self.zones]
        data["start"], data["goal"] = list(self.start), list(self.goal)
        data["bounds"] = [list(b) for b in self.bounds]
        for key in ("start_heading", "turn_radius"):
            if data[key] is None:
                del data[key]
        return data


BUILTIN_FOLDER = Path(__file__).parent / "scenarios"
"""The built-in scenarios, one TOML file each (``scenarios/`` in the repository points here)."""


def builtin_names(moving: bool = False) -> list[str]:
    """Names of the built-in scenarios whose zones stand still, the paper's first; ``moving``: of those whose
    zones move or appear (``scenarios/moving/``)."""
    names = sorted(p.stem for p in (BUILTIN_FOLDER / "moving" if moving else BUILTIN_FOLDER).glob("*.toml"))
    return sorted(names, key=lambda n: n != "paper")


def builtin_scenario(name: str = "paper") -> Scenario:
    """A built-in scenario by name (:func:`builtin_names`, either kind)."""
    known = builtin_names() + builtin_names(moving=True)
    if name not in known:
        raise ScenarioError("name", f"no built-in scenario {name!r}; known: {', '.join(known)}")
    return _builtin(name)


def builtin_path(name: str) -> Path:
    """The TOML file of a built-in scenario."""
    return BUILTIN_FOLDER / ("" if name in builtin_names() else "moving") / f"{name}.toml"


@cache
def _builtin(name: str) -> Scenario:
    return load_scenario(builtin_path(name))


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario from a TOML file; every missing key takes the paper's default."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError("file", f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError("file", f"{str(path)!r} is larger than {MAX_FILE_BYTES // 1024} KiB: not a scenario")
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark is accepted
    except UnicodeDecodeError as exc:
        raise ScenarioError("file", f"{str(path)!r} is not UTF-8 text (byte {exc.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("file", f"{str(path)!r} is not valid TOML: {exc}") from None
    return scenario_from_dict(data)


def scenario_from_dict(data: dict[str, Any]) -> Scenario:
    """Build a scenario from a dict in the TOML layout, checking keys and types."""
    if not isinstance(data, dict):
        raise ScenarioError("scenario", f"expected a table, got {type(data).__name__}")
    known = [f.name for f in dataclasses.fields(Scenario)]
    for key in data:
        if key not in known:
            raise ScenarioError(key, "unknown key" + _close_match(key, known))
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        kwargs[key] = _PARSERS[key](key, value)
    return Scenario(**kwargs)


def _close_match(key: str, known: list[str]) -> str:
    match = difflib.get_close_matches(key, known, n=1)
    return f" (did you mean {match[0]!r}?)" if match else f"; known keys: {', '.join(known)}"


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(key, f"expected a number, got {type(value).__name__} {value!r}")
    return float(value)


def _integer(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(key, f"expected an integer, got {type(value).__name__} {value!r}")
    return value


def _text(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ScenarioError(key, f"expected a string, got {type(value).__name__} {value!r}")
    return value


def _point(key: str, value: Any) -> Point:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ScenarioError(key, f"expected [x, y], got {value!r}")
    return (_number(key, value[0]), _number(key, value[1]))


def _bounds(key: str, value: Any) -> tuple[Point, Point]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ScenarioError(key, f"expected [[x_min, x_max], [y_min, y_max]], got {value!r}")
    return (_point(key, value[0]), _point(key, value[1]))


ZONE_KEYS = ("center", "radius", "velocity", "appears_at")
"""The keys of a ``[[zones]]`` table (the first two required)."""


def _zones(key: str, value: Any) -> tuple[Zone, ...]:
    if not isinstance(value, (list, tuple)):
        raise ScenarioError(key, f"expected a list of [[zones]] tables, got {value!r}")
    zones = []
    for i, item in enumerate(value):
        where = f"zones[{i}]"
        if isinstance(item, Zone):
            item = {"center": item.center, "radius": item.radius, "velocity": item.velocity,
                    "appears_at": item.appears_at}
        if not isinstance(item, dict):
            raise ScenarioError(where, f"expected a table with center and radius, got {item!r}")
        for sub in item:
            if sub not in ZONE_KEYS:
                raise ScenarioError(f"{where}.{sub}", "unknown key" + _close_match(sub, list(ZONE_KEYS)))
        for sub in ("center", "radius"):
            if sub not in item:
                raise ScenarioError(f"{where}.{sub}", "missing")
        zones.append(Zone(_point(f"{where}.center", item["center"]), _number(f"{where}.radius", item["radius"]),
                          _point(f"{where}.velocity", item.get("velocity", (0.0, 0.0))),
                          _number(f"{where}.appears_at", item.get("appears_at", 0.0))))
    return tuple(zones)


def _optional_number(key: str, value: Any) -> float | None:
    return None if value is None else _number(key, value)


def _heading(key: str, value: Any) -> float | str | None:
    if isinstance(value, str):
        if value != AUTO_HEADING:
            raise ScenarioError(key, f"must be a number of radians or {AUTO_HEADING!r}, got {_short(value)}")
        return value
    return _optional_number(key, value)


_PARSERS = {
    "name": _text, "start": _point, "goal": _point, "speed": _number, "dt": _number,
    "goal_radius": _number, "max_steps": _integer, "bounds": _bounds, "zones": _zones,
    "max_turn": _number, "start_heading": _heading, "turn_radius": _optional_number,
}


def _finite(key: str, value: float) -> None:
    if not math.isfinite(value):
        raise ScenarioError(key, f"must be a finite number, got {value!r}")


def _positive(key: str, value: float) -> None:
    _finite(key, value)
    if value <= 0:
        raise ScenarioError(key, f"must be positive, got {value!r}")


def _check_types(s: Scenario) -> None:
    """Parse each field once more, so a Scenario built in Python is checked like one read from TOML."""
    for key in ("start", "goal", "bounds"):
        object.__setattr__(s, key, _PARSERS[key](key, getattr(s, key)))
    object.__setattr__(s, "zones", _zones("zones", s.zones))
    for key in ("speed", "dt", "goal_radius", "max_turn"):
        object.__setattr__(s, key, _number(key, getattr(s, key)))
    _integer("max_steps", s.max_steps)
    _text("name", s.name)
    object.__setattr__(s, "start_heading", _heading("start_heading", s.start_heading))
    object.__setattr__(s, "turn_radius", _optional_number("turn_radius", s.turn_radius))


def _within(key: str, value: float, low: float = -MAX_MAGNITUDE, high: float = MAX_MAGNITUDE) -> None:
    if not low <= value <= high:
        raise ScenarioError(key, f"{value!r} is outside [{low:g}, {high:g}], what nogo can judge exactly "
                                 "(see nogo.scenario.MAX_MAGNITUDE); rescale the scenario")


def _validate(s: Scenario) -> None:
    _check_types(s)
    for key in ("speed", "dt", "goal_radius", "max_turn"):
        _positive(key, getattr(s, key))
    _within("goal_radius", s.goal_radius, 0.0)
    if not MIN_STEP_LENGTH <= s.step_length <= MAX_MAGNITUDE:
        raise ScenarioError("speed", f"speed * dt = {s.step_length!r} per step must lie in [{MIN_STEP_LENGTH:g}, "
                                     f"{MAX_MAGNITUDE:g}] length units")
    if s.max_turn > math.pi:
        raise ScenarioError("max_turn", f"must be at most pi radians per step, got {s.max_turn!r}")
    if not 1 <= s.max_steps <= MAX_STEPS:
        raise ScenarioError("max_steps", f"must be positive and at most {MAX_STEPS}, got {s.max_steps}")
    if s.start_heading is not None and s.start_heading != AUTO_HEADING:
        _finite("start_heading", s.start_heading)
    if s.turn_radius is not None:
        _positive("turn_radius", s.turn_radius)
        _within("turn_radius", s.turn_radius, MIN_STEP_LENGTH)
    for key in ("start", "goal"):
        for v in getattr(s, key):
            _finite(key, v)
            _within(key, v)
    for axis, (lo, hi) in zip("xy", s.bounds, strict=False):
        _finite("bounds", lo)
        _finite("bounds", hi)
        _within("bounds", lo)
        _within("bounds", hi)
        if lo >= hi:
            raise ScenarioError("bounds", f"{axis}: min {lo} must be below max {hi}")
    if not s.zones:
        raise ScenarioError("zones", "at least one zone is required")
    for i, z in enumerate(s.zones):
        _check_zone(f"zones[{i}]", z)
    for key in ("start", "goal"):
        _check_point_free(s, key, getattr(s, key))


def _check_zone(where: str, z: Zone) -> None:
    for v in z.center:
        _finite(f"{where}.center", v)
        _within(f"{where}.center", v)
    _positive(f"{where}.radius", z.radius)
    _within(f"{where}.radius", z.radius, MIN_RADIUS)
    for v in z.velocity:
        _finite(f"{where}.velocity", v)
        _within(f"{where}.velocity", v)
    _finite(f"{where}.appears_at", z.appears_at)
    _within(f"{where}.appears_at", z.appears_at, 0.0)


def _check_point_free(s: Scenario, key: str, p: Point) -> None:
    (x0, x1), (y0, y1) = s.bounds
    if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):
        raise ScenarioError(key, f"{list(p)} lies outside the bounds {[list(b) for b in s.bounds]}")
    for i, z in enumerate(s.zones):
        d = math.hypot(p[0] - z.center[0], p[1] - z.center[1])
        if d <= z.radius and not (key == "goal" and z.dynamic) and z.appears_at == 0.0:
            where = "inside" if d < z.radius else "on the edge of"
            raise ScenarioError(key, f"{list(p)} lies {where} zones[{i}] (centre {list(z.center)}, radius {z.radius})")


def point_is_free(s: Scenario, p: Point) -> bool:
    """True when ``p`` is inside the bounds and outside (not on) every zone."""
    try:
        _check_point_free(s, "point", p)
    except ScenarioError:
        return False
    return True


def check_starts(starts, name: str = "starts") -> np.ndarray:
    """Starts as a float array of shape (N, 2) (one [x, y] is one start); a clear error for anything else."""
    arr = np.asarray(starts) if not isinstance(starts, np.ndarray) else starts
    if arr.dtype.kind not in "iuf" or arr.size == 0:
        raise NogoError(f"{name} must be numbers of shape (N, 2) with N >= 1, got {_short(starts)}")
    arr = arr.astype(float)
    if arr.shape == (2,):
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise NogoError(f"{name} must have shape (N, 2), got {arr.shape}")
    if not np.isfinite(arr).all() or np.abs(arr).max() > MAX_MAGNITUDE:
        raise NogoError(f"{name} must be finite and within +-{MAX_MAGNITUDE:g}")
    return arr


def check_steps(steps, name: str = "steps") -> int | None:
    """A rollout length: None (the scenario's) or a whole number in [1, 2 * MAX_STEPS]."""
    if steps is None:
        return None
    return check_whole(name, int(steps) if isinstance(steps, np.integer) else steps, 1, 2 * MAX_STEPS)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def with_start_unchecked(scenario: Scenario, start, heading: float | str | None) -> Scenario:
    """``scenario`` from ``start`` with ``heading`` (radians, :data:`AUTO_HEADING` or None), *not* validated:
    for planning from many starts, where a start outside the bounds is planned and then judged
    ``out_of_bounds`` (the caller refuses starts in zones)."""
    return replace_unchecked(scenario, start=(float(start[0]), float(start[1])),
                             start_heading=None if heading is None else heading if heading == AUTO_HEADING
                             else float(heading))


def replace_unchecked(scenario: Scenario, **changes: Any) -> Scenario:
    """``scenario`` with some fields changed, *not* validated: for planning from many starts, or for a relaxed
    problem that a proof solves (a start outside the bounds or near a zone, shrunk zones, a grown goal disc)."""
    s = object.__new__(Scenario)
    for name in scenario.__dataclass_fields__:
        object.__setattr__(s, name, changes.pop(name) if name in changes else getattr(scenario, name))
    if changes:
        raise TypeError(f"Scenario has no fields {sorted(changes)}")
    return s


__all__ = [
    "AUTO_HEADING", "MAX_MAGNITUDE", "MAX_STEPS", "MIN_RADIUS", "Point", "Scenario", "Zone", "builtin_names",
    "builtin_scenario", "check_starts", "check_steps", "load_scenario", "point_is_free", "replace_unchecked",
    "scenario_from_dict", "with_start_unchecked"
]
