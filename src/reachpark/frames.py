"""Results in another frame: plans, closed-loop runs and scenarios moved between the
parking frame (where every computation runs) and the world frame of a world lot.

This is the output side of :mod:`reachpark.world`: planning, control and simulation
never convert frames; the CLI does, through these functions (a plan moves itself:
:meth:`reachpark.planning.plan.Plan.in_frame`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from reachpark.planning.plan import FRAMES
from reachpark.scenario import StartPose
from reachpark.world import FrameTransform, WorldGoal, WorldLotParams, WorldObstacle

if TYPE_CHECKING:
    from reachpark.planning.plan import Plan
    from reachpark.scenario import Scenario
    from reachpark.simulation.run import SimulationResult

__all__ = ["FRAMES", "plan_in_frame", "scenario_in_world", "simulation_in_frame"]

def plan_in_frame(plan: Plan, frame: str) -> Plan:
    """The plan with every pose, path and polygon in ``frame`` (``"world"`` or
    ``"parking"``): :meth:`reachpark.planning.plan.Plan.in_frame`.

    A plan is computed in the parking frame; the world-frame copy carries the
    transformed path, lot, start, intermediate and goal poses, ``frame = "world"``
    and no reachable set (its grid lives in the parking frame).
    """
    return plan.in_frame(frame)


_POSE_COLUMNS = (("x", "y", "psi"), ("x_ref", "y_ref", "psi_ref"))


def simulation_in_frame(result: SimulationResult, frame: str) -> SimulationResult:
    """A :class:`~reachpark.SimulationResult` with its plan and closed-loop log (the
    poses ``x, y, psi`` and ``x_ref, y_ref, psi_ref``) in ``frame``; errors, speeds
    and steering are frame-independent and stay as they are."""
    plan = plan_in_frame(result.plan, frame)
    if plan is result.plan:
        return result
    tr = result.tracking
    if tr is not None and tr.log:
        tf = result.scenario.world_transform
        log = dict(tr.log)
        for cx, cy, cp in _POSE_COLUMNS:
            if cx in log:
                xy = np.column_stack([log[cx], log[cy]])
                if frame == "world":
                    m, dpsi = tf.points_to_world(xy), tf.se2.theta
                else:
                    m, dpsi = tf.points_to_parking(xy), -tf.se2.theta
                log[cx], log[cy], log[cp] = m[:, 0], m[:, 1], np.asarray(log[cp]) + dpsi
        tr = dataclasses.replace(tr, log=log)
    return dataclasses.replace(result, plan=plan, tracking=tr)


def scenario_in_world(
    scenario: Scenario, x: float, y: float, psi_deg: float, name: str = ""
) -> Scenario:
    """A copy of a scenario as a world lot whose parking frame sits at ``(x, y,
    psi_deg)`` in the world: every restricted area, the workspace (as ``boundary``), the
    slot outline (as ``slot_corners``) and the start are mapped into the world frame,
    and the goal is given explicitly. Planning it gives the original plan up to the
    transform (used by the tests; handy to place a lot of the paper's on a map).
    """
    lot = scenario.build_lot()
    tf = FrameTransform(x, y, math.radians(psi_deg))
    obstacles = tuple(
        WorldObstacle(n, tuple(map(tuple, tf.points_to_world(np.asarray(a.exterior.coords)[:-1]))))
        for a, n in zip(lot.restricted_areas, lot.zone_names, strict=True)
    )
    corners = None
    if lot.slot is not None:
        xs0, ys0, xs1, ys1 = lot.slot.bounds
        pts = np.array([[xs0, ys1], [xs0, ys0], [xs1, ys0], [xs1, ys1]])
        corners = tuple(map(tuple, tf.points_to_world(pts)))
    boundary = tuple(map(tuple, tf.points_to_world(np.asarray(lot.workspace.exterior.coords)[:-1])))
    depth, half = 8.0, 7.0
    if lot.params is not None:
        depth = lot.params.corridor_width + 1.0
        half = lot.params.corridor_length / 2 + 1.0
    wl = WorldLotParams(
        goal=WorldGoal(float(x), float(y), float(psi_deg)),
        slot_corners=corners,
        obstacles=obstacles,
        boundary=boundary,
        grid_depth=depth,
        grid_half_length=half,
    )
    start = tf.poses_to_world(scenario.start_pose)
    return dataclasses.replace(
        scenario,
        name=name or f"{scenario.name}-world",
        lot=wl,
        start=StartPose.from_pose(start),
    )
