"""TPCAP-format parking cases: reader, slot classification, and a case generator.

A TPCAP case (the public automated-parking benchmark's format) is one CSV row::

    x0, y0, theta0, xf, yf, thetaf, m, n_1, ..., n_m,
    x_11, y_11, ..., x_1n_1, y_1n_1, ..., x_m1, y_m1, ..., x_mn_m, y_mn_m

start and goal poses of the rear-axle centre (metres, radians, headings not wrapped),
the number of obstacles ``m``, their vertex counts, then each obstacle's vertices.
:func:`load_tpcap` turns a case into a world-lot :class:`~reachpark.scenario.Scenario`:

* headings are wrapped to ``[-pi, pi)``;
* cases with coordinates beyond :data:`HUGE_COORDINATE` are re-centred at the goal
  (``lot.origin`` keeps the offset; world-frame outputs add it back);
* the workspace is the bounding box of the obstacles and of the start and goal
  footprints, grown by :data:`BOUNDARY_MARGIN` (the format has no boundary);
* the vehicle is the benchmark's (:data:`TPCAP_VEHICLE`: its geometry and its
  0.75 rad steering limit) unless one is given; ``--config`` overrides any of it
  (``vehicle.max_steer``, ...);
* every planner parameter keeps its default (the exact footprint in every stage, no
  margin, the grid derived from the lot), except ``planner.selection.psi_pref_deg``,
  which leans towards the start's driving direction (+45 deg for a start driving
  towards +y of the parking frame, -45 deg for -y); ``--config`` overrides any of it.

The numbers may be separated by commas, whitespace or line breaks (one row or one
column both work). :func:`classify_scenario` tells whether the goal is a reverse
perpendicular slot (what the reachable-set method plans). The package ships a few cases
of its own (:func:`builtin_cases`); :func:`perpendicular_case` generates more.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.errors import ConfigError, ScenarioError
from reachpark.geometry import wrap_angle
from reachpark.limits import read_input_text
from reachpark.vehicle import VehicleParams, footprint
from reachpark.world import SlotClass, WorldGoal, WorldLotParams, WorldObstacle, classify_slot

__all__ = [
    "BOUNDARY_MARGIN",
    "HUGE_COORDINATE",
    "TPCAP_VEHICLE",
    "TpcapCase",
    "builtin_cases",
    "classify_scenario",
    "format_tpcap",
    "load_tpcap",
    "parse_tpcap",
    "perpendicular_case",
    "read_tpcap",
    "scenario_from_case",
]

logger = logging.getLogger(__name__)

#: The benchmark's vehicle: wheelbase 2.8 m, front overhang 0.96 m, rear overhang
#: 0.929 m, width 1.942 m (length 4.689 m), steering limit 0.75 rad.
TPCAP_VEHICLE = VehicleParams(
    length=4.689, width=1.942, wheelbase=2.8, rear_overhang=0.929, max_steer=0.75
)

#: Cases with any coordinate beyond this [m] are re-centred at the goal.
HUGE_COORDINATE = 1000.0

#: Growth of the bounding box that becomes the workspace [m].
BOUNDARY_MARGIN = 2.0


@dataclass(frozen=True)
class TpcapCase:
    """The numbers of one TPCAP case (headings wrapped).

    Attributes
    ----------
    start, goal : ndarray (3,)
        Rear-axle poses ``(x, y, theta)`` [m, m, rad].
    obstacles : tuple of ndarray (n_i, 2)
        Obstacle vertices.
    raw_headings : (float, float)
        ``theta0``, ``thetaf`` as written in the file.
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    obstacles: tuple[NDArray[np.float64], ...]
    raw_headings: tuple[float, float] = (0.0, 0.0)


_SPLIT = re.compile(r"[,;\s]+")


def parse_tpcap(text: str, label: str = "case") -> TpcapCase:
    """Parse the text of a TPCAP case.

    Raises
    ------
    ConfigError
        Naming ``label``, the offending value (position and text) and what was
        expected.
    """
    tokens = [t for t in _SPLIT.split(text.strip()) if t]
    vals: list[float] = []
    for i, t in enumerate(tokens):
        try:
            v = float(t)
        except ValueError:
            raise ConfigError(f"{label}: value {i + 1} = {t!r}: expected a number") from None
        if not math.isfinite(v):
            raise ConfigError(f"{label}: value {i + 1} = {t!r}: expected a finite number")
        vals.append(v)
    if len(vals) < 7:
        raise ConfigError(
            f"{label}: {len(vals)} values: expected at least 7 "
            "(x0, y0, theta0, xf, yf, thetaf, m, ...)"
        )
    m_raw = vals[6]
    if m_raw != int(m_raw) or m_raw < 0:
        raise ConfigError(f"{label}: value 7 (m) = {m_raw!r}: expected an obstacle count >= 0")
    m = int(m_raw)
    if len(vals) < 7 + m:
        raise ConfigError(
            f"{label}: {len(vals)} values: expected at least {7 + m} (7 + m = {m} vertex counts)"
        )
    counts = vals[7 : 7 + m]
    for j, n in enumerate(counts):
        if n != int(n) or n < 3:
            raise ConfigError(
                f"{label}: value {8 + j} (n_{j + 1}) = {n!r}: expected a vertex count >= 3"
            )
    need = 7 + m + 2 * int(sum(counts))
    if len(vals) != need:
        raise ConfigError(
            f"{label}: {len(vals)} values: expected {need} "
            f"(7 + m + 2 * sum(n_i) with m = {m}, sum(n_i) = {int(sum(counts))})"
        )
    obstacles = []
    k = 7 + m
    for n in counts:
        n = int(n)
        obstacles.append(np.asarray(vals[k : k + 2 * n], dtype=float).reshape(n, 2))
        k += 2 * n
    start = np.array([vals[0], vals[1], wrap_angle(vals[2])])
    goal = np.array([vals[3], vals[4], wrap_angle(vals[5])])
    return TpcapCase(start, goal, tuple(obstacles), (vals[2], vals[5]))


def _case_resource(name: str) -> Any:
    res = resources.files("reachpark").joinpath("cases", f"{name}.csv")
    return res if res.is_file() else None


def builtin_cases() -> list[str]:
    """Names of the TPCAP-format cases shipped with the package."""
    files = resources.files("reachpark").joinpath("cases")
    return sorted(f.name[:-4] for f in files.iterdir() if f.name.endswith(".csv"))


def read_tpcap(path: str | FsPath) -> tuple[TpcapCase, str, str]:
    """Read a case file (or a built-in case by name).

    Returns
    -------
    (TpcapCase, name, label)
        The case, its name (the file's stem) and the label used in messages.
    """
    p = FsPath(path)
    if p.is_file() or "/" in str(path) or str(path).endswith(".csv"):
        label = str(p)
        try:
            text = read_input_text(p)
        except OSError as exc:
            raise ScenarioError(f"{label}: cannot read TPCAP case ({exc.strerror})") from None
        except UnicodeDecodeError:
            raise ScenarioError(f"{label}: not a text file (expected a TPCAP CSV row)") from None
        name = p.stem
    else:
        res = _case_resource(str(path))
        if res is None:
            raise ScenarioError(
                f"{path}: no such TPCAP case file; expected a .csv file or one of "
                f"{', '.join(builtin_cases())}"
            )
        label, name, text = f"{path}.csv", str(path), res.read_text(encoding="utf-8")
    try:
        case = parse_tpcap(text, label)
    except ConfigError as exc:
        raise ScenarioError(str(exc)) from None
    return case, name, label


def load_tpcap(
    path: str | FsPath, *, vehicle: VehicleParams | None = None, name: str | None = None
) -> Any:
    """Load a TPCAP case as a world-lot :class:`~reachpark.scenario.Scenario`.

    Parameters
    ----------
    path : str or path
        A case file, or the name of a built-in case (:func:`builtin_cases`).
    vehicle : VehicleParams, optional
        Default :data:`TPCAP_VEHICLE`.
    name : str, optional
        Scenario name; default the file's stem.

    Raises
    ------
    ScenarioError
        Unreadable or malformed file, invalid obstacle polygon, or a start pose that
        collides; the message names the file and the value.

    Examples
    --------
    >>> s = load_tpcap("perp-basic")
    >>> s.frame, s.vehicle.wheelbase
    ('world', 2.8)
    """
    case, stem, label = read_tpcap(path)
    return scenario_from_case(case, vehicle=vehicle, name=name or stem, label=label)


def scenario_from_case(
    case: TpcapCase | str,
    *,
    vehicle: VehicleParams | None = None,
    name: str = "case",
    label: str = "case",
) -> Any:
    """A world-lot :class:`~reachpark.scenario.Scenario` of a parsed case (or of the
    text of one), with the rules of :func:`load_tpcap`.

    Raises
    ------
    ScenarioError
        Malformed text, invalid obstacle polygon, or a colliding start pose; the
        message starts with ``label``.
    """
    from reachpark.scenario import Scenario, StartPose, check_geometry

    try:
        if isinstance(case, str):
            case = parse_tpcap(case, label)
        veh = vehicle or TPCAP_VEHICLE
        return _scenario(case, veh, name, label, Scenario, StartPose, check_geometry)
    except ConfigError as exc:
        msg = str(exc)
        raise ScenarioError(msg if msg.startswith(label) else f"{label}: {msg}") from None


def _obstacle_name(vertices: NDArray[np.float64], j: int) -> str:
    """A label for figures from the obstacle's shape: ``"parked"`` for a vehicle-sized
    rectangle, ``"wall"`` for a long thin one, else ``"obstacle <j+1>"``."""
    from shapely.geometry import Polygon

    try:
        rect = Polygon(vertices).minimum_rotated_rectangle
        c = np.asarray(rect.exterior.coords)[:4]
        a, b = sorted((float(np.hypot(*(c[1] - c[0]))), float(np.hypot(*(c[2] - c[1])))))
    except Exception:  # degenerate: validated (and reported) by WorldObstacle
        return f"obstacle {j + 1}"
    if 1.4 <= a <= 2.6 and 3.5 <= b <= 6.5:
        return "parked"
    if a > 0 and b / a >= 8.0:
        return "wall"
    return f"obstacle {j + 1}"


def _scenario(
    case: TpcapCase, veh: VehicleParams, name: str, label: str, Scenario, StartPose, check
) -> Any:
    coords = np.vstack([case.start[None, :2], case.goal[None, :2], *case.obstacles])
    origin = (0.0, 0.0)
    if float(np.abs(coords).max()) > HUGE_COORDINATE:
        origin = (float(case.goal[0]), float(case.goal[1]))
        logger.info("%s: large coordinates, re-centred at the goal %s", label, origin)
    o = np.asarray(origin)
    obstacles = []
    for j, ob in enumerate(case.obstacles):
        pts = tuple((float(x), float(y)) for x, y in ob - o)
        try:
            obstacles.append(WorldObstacle(_obstacle_name(ob, j), pts))
        except ConfigError as exc:
            raise ConfigError(f"obstacle {j + 1} (of {len(case.obstacles)}): {exc}") from None
    start = case.start - np.array([o[0], o[1], 0.0])
    goal = case.goal - np.array([o[0], o[1], 0.0])
    fps = footprint(veh, np.vstack([start, goal])).reshape(-1, 2)
    allp = np.vstack([fps, *(ob - o for ob in case.obstacles)])
    lo = allp.min(axis=0) - BOUNDARY_MARGIN
    hi = allp.max(axis=0) + BOUNDARY_MARGIN
    boundary = ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]))
    lot = WorldLotParams(
        goal=WorldGoal(float(goal[0]), float(goal[1]), math.degrees(float(goal[2]))),
        obstacles=tuple(obstacles),
        boundary=tuple((float(x), float(y)) for x, y in boundary),
        origin=origin,
    )
    base = Scenario()
    scen = Scenario(
        name=name,
        description=f"TPCAP case {name}",
        vehicle=veh,
        lot=lot,
        start=StartPose(float(start[0]), float(start[1]), math.degrees(float(start[2]))),
        source=label,
    )
    # psi_pref towards the start's driving direction along the aisle (the paper's 45 deg
    # for a start heading +y in the parking frame, mirrored for -y).
    sp = scen.start_pose
    psi_pref = 45.0 if math.sin(float(sp[2])) >= 0 else -45.0
    planner = dataclasses.replace(
        base.planner,
        selection=dataclasses.replace(base.planner.selection, psi_pref_deg=psi_pref),
    )
    scen = dataclasses.replace(scen, planner=planner)
    check(scen)
    return scen


def classify_scenario(scenario: Any) -> SlotClass:
    """The kind of slot a scenario's goal sits in (see :func:`reachpark.world.classify_slot`)."""
    return classify_slot(scenario.build_lot(), scenario.vehicle)


def format_tpcap(
    start: ArrayLike, goal: ArrayLike, obstacles: list[ArrayLike], *, digits: int = 6
) -> str:
    """One TPCAP CSV row (with a trailing newline)."""
    obs = [np.asarray(o, dtype=float).reshape(-1, 2) for o in obstacles]
    vals: list[float] = [*np.asarray(start, float), *np.asarray(goal, float), len(obs)]
    vals += [len(o) for o in obs]
    for o in obs:
        vals += o.ravel().tolist()

    def fmt(v: float) -> str:
        return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:.{digits}f}"

    return ",".join(fmt(float(v)) for v in vals) + "\n"


def _rect(cx: float, cy: float, length: float, width: float, angle: float) -> NDArray[np.float64]:
    """Corners of a rectangle centred at (cx, cy), its length along ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    loc = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [length / 2, width / 2]
    return np.column_stack([cx + c * loc[:, 0] - s * loc[:, 1], cy + s * loc[:, 0] + c * loc[:, 1]])


def _neighbours(rng: np.random.Generator, sw: float, both: bool) -> list[NDArray[np.float64]]:
    """Vehicles in the three slots on each side of the target (slot width ``sw``):
    shifted, set back and turned at random, kept out of the target slot; a slot
    beside the target is empty with probability 0.1 unless ``both``, but never both
    (with neither neighbour the goal is no slot: nothing bounds it at the sides)."""
    out: list[NDArray[np.float64]] = []
    empty_beside = False
    for k in (-3, -2, -1, 1, 2, 3):
        if abs(k) == 1 and rng.random() < 0.1 and not both and not empty_beside:
            empty_beside = True
            continue  # an empty slot beside the target
        pl, pw = rng.uniform(4.5, 4.9), rng.uniform(1.8, 1.95)
        spare = sw - pw
        dx = rng.uniform(-spare / 3, spare / 3)
        setback = rng.uniform(0.0, 0.4)
        ang = math.radians(rng.uniform(-6.0, 6.0))
        cx, cy = k * sw + dx, setback + pl / 2
        corners = _rect(cx, cy, pl, pw, math.pi / 2 + ang)
        # Keep a turned neighbour out of the target slot (|x| <= sw / 2).
        shift = 0.0
        if k > 0:
            shift = max(0.0, sw / 2 + 0.05 - float(corners[:, 0].min()))
        else:
            shift = -max(0.0, float(corners[:, 0].max()) - (-sw / 2 - 0.05))
        corners[:, 0] += shift
        out.append(corners)
    return out


def _far_side(
    rng: np.random.Generator, sw: float, far: float, half_row: float
) -> list[NDArray[np.float64]]:
    """What closes the aisle at ``y = far``: a wall or (probability 0.5) a row of
    parked vehicles."""
    if rng.random() < 0.5:
        return [_rect(0.0, far + 0.15, 2 * half_row, 0.3, 0.0)]  # wall
    out: list[NDArray[np.float64]] = []
    for k in range(-4, 5):
        pl = rng.uniform(4.5, 4.9)
        cx = k * sw + rng.uniform(-0.2, 0.2)
        out.append(_rect(cx, far + 0.1 + pl / 2, pl, rng.uniform(1.8, 1.95), math.pi / 2))
    return out


def _start_pose(
    rng: np.random.Generator, start_side: int | None, y_mid: float
) -> tuple[NDArray[np.float64], float]:
    """The start in the aisle (centre line ``y_mid``), 4-9 m from the slot heading
    towards it, and its side (``start_side`` or drawn)."""
    side = 1.0 if rng.random() < 0.5 else -1.0
    if start_side is not None:
        if start_side not in (1, -1):
            raise ConfigError(f"start_side = {start_side!r}: expected 1 or -1")
        side = float(start_side)
    sx = -side * rng.uniform(4.0, 9.0)
    sy = y_mid + rng.uniform(-0.3, 0.3)
    return np.array([sx, sy, 0.0 if side > 0 else math.pi]), side


def _random_transform(
    rng: np.random.Generator,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    obstacles: list[NDArray[np.float64]],
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[NDArray[np.float64]]]:
    """The case turned by a random angle and moved by up to 50 m along each axis."""
    th = rng.uniform(-math.pi, math.pi)
    t = rng.uniform(-50.0, 50.0, size=2)
    c, s = math.cos(th), math.sin(th)
    rot = np.array([[c, -s], [s, c]])

    def tf_pts(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return p @ rot.T + t

    return (
        np.array([*tf_pts(start[:2]), start[2] + th]),
        np.array([*tf_pts(goal[:2]), goal[2] + th]),
        [tf_pts(o) for o in obstacles],
    )


def perpendicular_case(
    rng: np.random.Generator | int,
    *,
    aisle_width: float | None = None,
    slot_width: float | None = None,
    pillar: bool | None = None,
    vehicle: VehicleParams | None = None,
    transform: bool = True,
    start_side: int | None = None,
    both_neighbours: bool = False,
) -> dict[str, Any]:
    """A random reverse perpendicular parking case in TPCAP form.

    The slot row runs along x; the target slot's back line is y = 0, its mouth
    y = ``slot_length`` (5.3 m), the aisle above it ``aisle_width`` wide (5.0-8.0 m),
    closed by a wall or a row of parked vehicles. Neighbour vehicles (4.5-4.9 m x
    1.8-1.95 m) stand in the slots beside the target, each shifted laterally within
    its slot (up to a third of the spare width), set back 0-0.4 m and turned by up to
    +-6 deg; one slot beside may be empty. A curb lies behind the row. Optionally a pillar
    (0.6 m square) stands at the far side of the aisle near the slot. The start is in
    the aisle, 4-9 m along it from the slot, heading along the aisle towards the
    slot. With ``transform`` the whole case is turned and moved at random.

    Parameters
    ----------
    rng : numpy Generator or int seed
    aisle_width, slot_width : float, optional
        Default drawn from [5.0, 8.0] and [2.4, 3.0] m.
    pillar : bool, optional
        Default drawn (probability 0.5).
    vehicle : VehicleParams, optional
        Default :data:`TPCAP_VEHICLE` (sets the goal's rear-axle position).
    transform : bool
        Apply a random rigid transform.
    start_side : {1, -1}, optional
        The start lies on the ``-x`` side of the slot heading ``+x`` (1) or on the
        ``+x`` side heading ``-x`` (-1); default drawn.
    both_neighbours : bool
        Both slots beside the target hold a vehicle (else each may be empty with
        probability 0.1).

    Returns
    -------
    dict
        ``text`` (the CSV row), ``start``, ``goal``, ``obstacles`` and the drawn
        ``params``.
    """
    rng = np.random.default_rng(rng)
    veh = vehicle or TPCAP_VEHICLE
    aw = float(aisle_width if aisle_width is not None else rng.uniform(5.0, 8.0))
    sw = float(slot_width if slot_width is not None else rng.uniform(2.4, 3.0))
    has_pillar = bool(pillar if pillar is not None else rng.random() < 0.5)
    sl = 5.3
    half_row = 13.0
    obstacles = _neighbours(rng, sw, both_neighbours)
    # Curb behind the row.
    obstacles.append(_rect(0.0, -0.45, 2 * half_row, 0.3, 0.0))
    far = sl + aw
    obstacles += _far_side(rng, sw, far, half_row)
    if has_pillar:
        px = rng.uniform(-3.0, 3.0)
        obstacles.append(_rect(px, far - 0.3, 0.6, 0.6, 0.0))
    goal = np.array([0.0, veh.rear_overhang + 0.3, math.pi / 2])
    start, side = _start_pose(rng, start_side, sl + aw / 2)
    sx = float(start[0])
    params = {
        "aisle_width": aw,
        "slot_width": sw,
        "pillar": has_pillar,
        "start_along_aisle": float(abs(sx)),
        "start_side": int(side),
    }
    if transform:
        start, goal, obstacles = _random_transform(rng, start, goal, obstacles)
    text = format_tpcap(start, goal, obstacles)
    return {"text": text, "start": start, "goal": goal, "obstacles": obstacles, "params": params}
