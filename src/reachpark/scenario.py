"""Scenarios: one frozen tree of every parameter of a run, loaded from TOML.

A scenario names the lot, the vehicle, the start pose, the planner (local planner,
reachable-set grid, selection weights, Hybrid A*), the controller, the plant and the
disturbance profile. The paper's six scenarios ship with the package
(:func:`builtin_scenarios`); any TOML file with the same schema is a scenario too.
Every key can be addressed by a dotted name (``controller.mpc.horizon``) for overrides.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark._validate import (
    check_finite,
    check_positive,
    check_seed,
    fail,
    short_repr,
)
from reachpark.config import (
    anchor,
    apply_overrides,
    flatten,
    from_mapping,
    to_mapping,
    unknown_name,
)
from reachpark.control.config import ControllerConfig
from reachpark.errors import ConfigError, ScenarioError
from reachpark.limits import read_input_text
from reachpark.lot import CorridorLotParams, Lot, ObstacleZone
from reachpark.planning.config import (
    ClothoidConfig,
    HybridAStarConfig,
    ReachableConfig,
    SelectionConfig,
    SmootherConfig,
)
from reachpark.plugins import load_plugins
from reachpark.simulation.config import (
    DisturbanceConfig,
    ObjectEvent,
    PlantConfig,
    SimulationConfig,
)
from reachpark.vehicle import VehicleParams
from reachpark.world import FrameTransform, WorldLotParams, WorldObstacle

__all__ = [
    "PlannerConfig",
    "Scenario",
    "StartPose",
    "builtin_scenarios",
    "check_geometry",
    "check_scenario",
    "event_parameters",
    "event_scenarios",
    "load_scenario",
    "scenario_from_mapping",
    "with_plugins",
]


@dataclass(frozen=True)
class StartPose:
    """Start pose of the rear-axle centre (parking frame). ``psi_deg`` in degrees."""

    x: float = 8.155
    y: float = -4.5
    psi_deg: float = 90.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "psi_deg"):
            object.__setattr__(self, name, check_finite("start", name, getattr(self, name)))

    @property
    def pose(self) -> np.ndarray:
        """``(x, y, psi)`` with psi in radians."""
        return np.array([self.x, self.y, math.radians(self.psi_deg)])

    @classmethod
    def from_pose(cls, pose: Any) -> StartPose:
        """From ``(x, y, psi)`` with psi in radians."""
        p = np.asarray(pose, dtype=float)
        return cls(float(p[0]), float(p[1]), math.degrees(float(p[2])))


@dataclass(frozen=True)
class PlannerConfig:
    """Everything the planning pipeline uses.

    Parameters
    ----------
    clothoid : ClothoidConfig
        Local planner (curvature law, tolerances, rollout steps).
    reachable : ReachableConfig
        Reachable-set grid and body model.
    selection : SelectionConfig
        Cost J weights and psi_pref.
    hybrid_astar : HybridAStarConfig
        Global planner.
    verify_step : float
        Sampling of the exact-footprint verification of every plan [m] (<= 0.05).
    smoother : SmootherConfig
        Smoothing of the global stage (:mod:`reachpark.planning.smoother`).

    The safety margin of the body (``reachable.safety_margin``,
    ``hybrid_astar.safety_margin``) must be the same in both; plans are verified with
    it (:attr:`safety_margin`).
    """

    clothoid: ClothoidConfig = field(default_factory=ClothoidConfig)
    reachable: ReachableConfig = field(default_factory=ReachableConfig)
    selection: SelectionConfig = field(default_factory=SelectionConfig)
    hybrid_astar: HybridAStarConfig = field(default_factory=HybridAStarConfig)
    verify_step: float = 0.05
    smoother: SmootherConfig = field(default_factory=SmootherConfig)

    def __post_init__(self) -> None:
        v = check_positive("planner", "verify_step", self.verify_step)
        if v > 0.05:
            raise fail("planner", "verify_step", repr(v), "at most 0.05 m")
        m_r, m_h = self.reachable.safety_margin, self.hybrid_astar.safety_margin
        if m_r != m_h:
            raise fail(
                "planner",
                "hybrid_astar.safety_margin",
                repr(m_h),
                f"the same as reachable.safety_margin = {m_r!r}",
            )

    @property
    def safety_margin(self) -> float:
        """Safety margin of the body [m] in search, reachable set and verification."""
        return self.reachable.safety_margin


@dataclass(frozen=True)
class Scenario:
    """All parameters of one run.

    Build from a TOML file with :func:`load_scenario`; vary with :meth:`with_overrides`.

    The lot is a corridor lot (:class:`~reachpark.lot.CorridorLotParams`, given in the
    parking frame) or a world lot (:class:`~reachpark.world.WorldLotParams`, given in
    a world frame); the start pose is given in the same frame as the lot (for a world
    lot relative to its ``origin``). Planning always runs in the parking frame
    (:attr:`start_pose`, :meth:`build_lot`); :attr:`world_transform` maps outputs back.

    ``plugins`` are the modules and files (:mod:`reachpark.plugins`) whose
    registrations the scenario needs (a controller of one's own); they are loaded
    before the scenario is built and again by :func:`reachpark.simulate` in any process.
    """

    name: str = "custom"
    description: str = ""
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    lot: CorridorLotParams | WorldLotParams = field(default_factory=CorridorLotParams)
    start: StartPose = field(default_factory=StartPose)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    plant: PlantConfig = field(default_factory=PlantConfig)
    disturbance: DisturbanceConfig = field(
        default_factory=lambda: DisturbanceConfig.profile("mild")
    )
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    events: tuple[ObjectEvent, ...] = ()
    seed: int = 0
    source: str = ""
    plugins: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "seed", check_seed("", "seed", self.seed))
        object.__setattr__(self, "events", _events(self.events))

    def parking_events(self) -> tuple[ObjectEvent, ...]:
        """The scenario's :attr:`events` in the parking frame (where the loop runs)."""
        if not self.events or not isinstance(self.lot, WorldLotParams):
            return self.events
        to_parking = self.lot.table_transform(self.vehicle)
        out = []
        for e in self.events:
            pts = np.array([(x, y, 0.0) for x, y in e.polygon])
            pp = to_parking.poses_to_parking(pts)
            # a velocity is a difference of two points
            p0 = to_parking.poses_to_parking(np.array([0.0, 0.0, 0.0]))
            p1 = to_parking.poses_to_parking(np.array([e.velocity[0], e.velocity[1], 0.0]))
            out.append(
                dataclasses.replace(
                    e,
                    polygon=tuple((float(a), float(b)) for a, b in pp[:, :2]),
                    velocity=(float(p1[0] - p0[0]), float(p1[1] - p0[1])),
                )
            )
        return tuple(out)

    @property
    def start_pose(self) -> np.ndarray:
        """Start pose ``(x, y, psi)`` [m, m, rad] in the parking frame."""
        if isinstance(self.lot, WorldLotParams):
            return self.lot.table_transform(self.vehicle).poses_to_parking(self.start.pose)
        return self.start.pose

    @property
    def frame(self) -> str:
        """The frame the lot is given in: ``"world"`` or ``"parking"``."""
        return "world" if isinstance(self.lot, WorldLotParams) else "parking"

    @property
    def world_transform(self) -> FrameTransform:
        """Parking frame -> world frame (the identity for a corridor lot)."""
        if isinstance(self.lot, WorldLotParams):
            return self.lot.transform(self.vehicle)
        return FrameTransform.identity()

    def with_start_pose(self, pose: Any) -> Scenario:
        """A copy starting at ``pose`` ``(x, y, psi [rad])`` given in the parking frame
        (stored in the scenario's own frame)."""
        p = np.asarray(pose, dtype=float)
        if isinstance(self.lot, WorldLotParams):
            p = self.lot.table_transform(self.vehicle).poses_to_world(p)
        return dataclasses.replace(self, start=StartPose.from_pose(p))

    def build_lot(self) -> Lot:
        """The lot's geometry for this scenario's vehicle (parking frame)."""
        if isinstance(self.lot, WorldLotParams):
            from reachpark.world import build_world_lot

            return build_world_lot(self.lot, self.vehicle)
        return Lot.corridor_lot(self.lot, self.vehicle)

    def with_overrides(self, overrides: dict[str, Any]) -> Scenario:
        """A copy with dotted-name overrides (``{"controller.mpc.horizon": 30}``).

        Overrides that change the lot of a built-in scenario also rename it (unless
        they set ``name``): the result is no longer the scenario of that name.

        Examples
        --------
        >>> s = load_scenario("7m-bottom").with_overrides({"lot.corridor_width": 6.5})
        >>> s.name, s.description
        ('7m-bottom-modified', '7m-bottom with lot.corridor_width = 6.5')
        """
        ov = dict(overrides)
        prof = ov.pop("disturbance.profile", None)
        if isinstance(ov.get("disturbance"), str):  # ``disturbance = "harsh"``, as in files
            prof = ov.pop("disturbance")
        base = self
        if prof is not None:
            base = dataclasses.replace(self, disturbance=_profile(prof))
        events = {k: ov.pop(k) for k in list(ov) if k.startswith("events.")}
        if events:
            base = dataclasses.replace(base, events=_override_events(base.events, events))
        new = apply_overrides(base, ov) if ov else base
        if new.lot != self.lot and "name" not in ov and self.name in builtin_scenarios():
            changed = ", ".join(
                f"{k} = {v!r}" for k, v in flatten(ov).items() if k.startswith("lot")
            )
            new = dataclasses.replace(
                new, name=f"{self.name}-modified", description=f"{self.name} with {changed}"
            )
        return new

    def to_dict(self) -> dict[str, Any]:
        """Every parameter as plain data (written into every output)."""
        return to_mapping(self)


def _profile(name: Any) -> DisturbanceConfig:
    try:
        return DisturbanceConfig.profile(name)
    except ConfigError as exc:
        raise ConfigError(param="disturbance.profile", detail=f" = {name!r}: {exc}") from None


_SCHEMA_TOP = (
    "name",
    "description",
    "vehicle",
    "lot",
    "start",
    "planner",
    "controller",
    "plant",
    "disturbance",
    "simulation",
    "events",
    "seed",
    "plugins",
)


def scenario_from_mapping(
    data: dict[str, Any], *, source: str = "", base_dir: str | FsPath | None = None
) -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML mapping (strict).

    ``plugins`` are loaded first (relative file paths against ``base_dir``, default the
    working directory), so that the names they register are valid in the rest.
    """
    data = dict(data)
    unknown = [k for k in data if k not in _SCHEMA_TOP]
    if unknown:
        raise unknown_name(unknown[0], _SCHEMA_TOP, "key")
    plugins = data.pop("plugins", [])
    if isinstance(plugins, str):
        plugins = [plugins]
    if not isinstance(plugins, list):
        raise ConfigError(f"plugins = {plugins!r}: expected a list of module names or .py files")
    data["plugins"] = load_plugins(plugins, base_dir)
    dist = data.pop("disturbance", None)
    lot = data.pop("lot", None)
    kwargs: dict[str, Any] = {}
    if lot is not None:
        if not isinstance(lot, dict):
            raise ConfigError(f"lot = {lot!r}: expected a table")
        lot = dict(lot)
        kind = lot.pop("type", "corridor")
        if kind not in ("corridor", "world"):
            raise ConfigError(f"lot.type = {kind!r}: expected 'corridor' or 'world'")
        if kind == "world":
            obstacles = lot.pop("obstacles", [])
            if not isinstance(obstacles, list):
                raise ConfigError(f"lot.obstacles = {obstacles!r}: expected a list of tables")
            obs = []
            for i, z in enumerate(obstacles):
                if not isinstance(z, dict):
                    raise ConfigError(f"lot.obstacles[{i}] = {z!r}: expected a table")
                obs.append(from_mapping(WorldObstacle, z, f"lot.obstacles[{i}]"))
            lot = {**lot, "obstacles": tuple(obs)}
        zones = [] if kind == "world" else lot.pop("obstacle_zones", [])
        zs = []
        for i, z in enumerate(zones):
            if not isinstance(z, dict):
                raise ConfigError(f"lot.obstacle_zones[{i}] = {z!r}: expected a table")
            zs.append(from_mapping(ObstacleZone, z, f"lot.obstacle_zones[{i}]"))
        if kind == "world":
            kwargs["lot"] = from_mapping(WorldLotParams, lot, "lot")
        else:
            kwargs["lot"] = dataclasses.replace(
                from_mapping(CorridorLotParams, lot, "lot"), obstacle_zones=tuple(zs)
            )
    events = data.pop("events", None)
    if events is not None:
        kwargs["events"] = _events(events)
    scen = from_mapping(Scenario, {**data, **kwargs}, "")
    if dist is not None:
        if isinstance(dist, str):
            dist = {"profile": dist}
        if not isinstance(dist, dict):
            raise ConfigError(f"disturbance = {dist!r}: expected a table or a profile name")
        dist = dict(dist)
        base = _profile(dist.pop("profile", "mild"))
        try:
            scen = dataclasses.replace(
                scen, disturbance=apply_overrides(base, dist) if dist else base
            )
        except ConfigError as exc:
            raise anchor(exc, "disturbance", DisturbanceConfig) from None
    scen = dataclasses.replace(scen, source=source)
    check_geometry(scen)
    return scen


def with_plugins(scen: Scenario, plugins: tuple[str, ...]) -> Scenario:
    """``scen`` recording ``plugins`` too (normalised specs of
    :func:`reachpark.plugins.load_plugins`), after its own."""
    merged = tuple(dict.fromkeys((*scen.plugins, *plugins)))
    return scen if merged == scen.plugins else dataclasses.replace(scen, plugins=merged)


def _events(events: Any) -> tuple[ObjectEvent, ...]:
    """The ``[[events]]`` tables of a scenario file, validated."""
    if not isinstance(events, list | tuple):
        raise ConfigError(f"events = {events!r}: expected a list of tables ([[events]])")
    out = []
    for i, e in enumerate(events):
        if isinstance(e, ObjectEvent):
            out.append(e)
            continue
        if not isinstance(e, dict):
            raise ConfigError(f"events[{i}] = {e!r}: expected a table")
        out.append(from_mapping(ObjectEvent, e, f"events[{i}]"))
    return tuple(out)


def event_parameters(events: tuple[ObjectEvent, ...]) -> list[str]:
    """Dotted names of the events' scalar parameters (``events.0.t``, ``events.0.dx``,
    ...): what a study may vary."""
    return [f"events.{i}.{f}" for i in range(len(events)) for f in ("t", "until", "dx", "dy")]


def _override_events(
    events: tuple[ObjectEvent, ...], overrides: dict[str, Any]
) -> tuple[ObjectEvent, ...]:
    """``events`` with dotted overrides ``events.<i>.<field>``, validated."""
    out = list(events)
    for key, value in overrides.items():
        parts = key.split(".")
        if len(parts) != 3 or not parts[1].isdigit():
            raise ConfigError(f"{key}: expected events.<index>.<field> (events.0.t)")
        i, name = int(parts[1]), parts[2]
        if i >= len(out):
            raise ConfigError(f"{key}: no such event (the scenario has {len(out)})")
        data = {**to_mapping(out[i]), name: value}
        out[i] = from_mapping(ObjectEvent, data, f"events.{i}")
    return tuple(out)


def check_geometry(scen: Scenario) -> None:
    """Raise :class:`ConfigError` when the lot is implausibly large or the start pose
    is outside the lot or its footprint collides."""
    from reachpark.limits import check_lot_extent

    if isinstance(scen.lot, CorridorLotParams):  # before building its parked cars
        p = scen.lot
        check_lot_extent((0.0, 0.0, p.slot_length + p.corridor_width, p.corridor_length), "lot")
    lot = scen.build_lot()
    check_lot_extent(lot.bounds, "lot")  # size preflight: a lot, not a country
    pose = scen.start_pose
    if not lot.contains_pose(pose):
        raise ConfigError(
            f"start = ({scen.start.x}, {scen.start.y}, {scen.start.psi_deg} deg): "
            f"outside the lot (workspace bounds {tuple(round(b, 3) for b in lot.bounds)})"
        )
    if not bool(lot.footprint_free(pose[None], scen.vehicle)[0]):
        raise ConfigError(
            f"start = ({scen.start.x}, {scen.start.y}, {scen.start.psi_deg} deg): the vehicle "
            "footprint collides with a restricted area"
        )


def event_scenarios() -> list[str]:
    """Names of the built-in scenarios with events (objects that appear): the paper's
    7m-bottom with a pedestrian on the reverse path, a box on the forward path and an
    object that blocks the slot for good."""
    files = resources.files("reachpark").joinpath("scenarios", "events")
    return sorted(f.name[:-5] for f in files.iterdir() if f.name.endswith(".toml"))


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package (the paper's six)."""
    files = resources.files("reachpark").joinpath("scenarios")
    order = ["7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom"]
    names = sorted(f.name[:-5] for f in files.iterdir() if f.name.endswith(".toml"))
    return [n for n in order if n in names] + [n for n in names if n not in order]


def load_scenario(name_or_path: str | FsPath, overrides: dict[str, Any] | None = None) -> Scenario:
    """Load a built-in scenario by name, or a scenario TOML file by path.

    Parameters
    ----------
    name_or_path : str or path
        ``"7m-bottom"`` etc. (see :func:`builtin_scenarios`) or a ``.toml`` file.
    overrides : dict, optional
        Dotted-name overrides applied after loading.

    Raises
    ------
    ScenarioError
        Unknown name, unreadable file, or invalid content; the message names the file,
        the key and the value.

    Examples
    --------
    >>> s = load_scenario("7m-bottom")
    >>> s.lot.corridor_width
    7.0
    """
    name = str(name_or_path)
    if isinstance(name_or_path, FsPath) or name.endswith(".toml") or "/" in name:
        path = FsPath(name)
        label = str(path)
        base_dir: FsPath | None = path.parent
        try:
            text = read_input_text(path)
        except OSError as exc:
            raise ScenarioError(f"{label}: cannot read scenario file ({exc.strerror})") from None
        except UnicodeDecodeError as exc:
            raise ScenarioError(f"{label}: not a UTF-8 text file (byte {exc.start})") from None
    else:
        res = resources.files("reachpark").joinpath("scenarios", f"{name}.toml")
        if not res.is_file():
            res = resources.files("reachpark").joinpath("scenarios", "events", f"{name}.toml")
        if not res.is_file():
            raise ScenarioError(
                f"{name}: unknown scenario; expected a .toml file or one of "
                f"{', '.join(builtin_scenarios() + event_scenarios())}"
            )
        label = f"{name}.toml"
        base_dir = None
        text = res.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{label}: invalid TOML ({exc})") from None
    try:
        scen = scenario_from_mapping(data, source=label, base_dir=base_dir)
        if overrides:
            scen = scen.with_overrides(overrides)
            check_geometry(scen)
    except ConfigError as exc:
        raise ScenarioError(f"{label}: {exc}") from None
    return scen


def check_scenario(value: Any, name: str = "scenario") -> Scenario:
    """Return ``value`` if it is a :class:`Scenario`, else raise.

    Parameters
    ----------
    value : object
        What a caller passed as a scenario.
    name : str
        The parameter's name in the message.

    Returns
    -------
    Scenario
        ``value`` itself.

    Raises
    ------
    ConfigError
        If ``value`` is not a :class:`Scenario` (a name or a path gets a hint to load
        it first).

    Examples
    --------
    >>> check_scenario("7m-free")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: scenario = '7m-free': expected a reachpark.Scenario (load it...
    """
    if isinstance(value, Scenario):
        return value
    hint = (
        f" (load it first: reachpark.load_scenario({str(value)!r}))"
        if isinstance(value, str | os.PathLike)
        else ""
    )
    raise fail("", name, short_repr(value), f"a reachpark.Scenario{hint}")
