"""Polyline queries and the pure-pursuit arc against closed forms on circles."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from reachpark.control.pure_pursuit import pursuit_curvature
from reachpark.control.reference import Polyline

R = 5.0
DS = 0.05


def _circle(direction: int = 1) -> Polyline:
    """Counter-clockwise (direction 1) or clockwise quarter-and-more of a circle of
    radius R about the origin, from (R, 0), nodes every DS of arc."""
    s = np.arange(0.0, 2.0 * R + 1e-9, DS)
    ang = direction * s / R
    return Polyline(s, R * np.cos(ang), R * np.sin(ang))


@given(ang=st.floats(0.2, 1.8), r=st.floats(3.0, 7.0), direction=st.sampled_from([1, -1]))
def test_projection_on_a_circle(ang, r, direction):
    line = _circle(direction)
    p = (r * math.cos(direction * ang), r * math.sin(direction * ang))
    s, e = line.project(*p, R * ang - 1.0, R * ang + 1.0)
    chord = DS**2 / (8 * R)
    # s is linear along each chord: exact at the nodes, within a fraction of DS between
    assert math.isclose(s, R * ang, abs_tol=DS / 2)
    # left of the driving direction: inside the circle when driving counter-clockwise;
    # within the chord error h, seen from radius r: the chord's line lies R cos(ds/2R)
    # from the centre, the point up to r (1 - cos(ds/2R)) = r h / R off its radius
    assert math.isclose(e, direction * (R - r), abs_tol=(1.0 + r / R) * chord + 1e-9)


def test_projection_extends_the_end_pieces():
    line = Polyline([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.0, 0.0, 0.0])
    assert line.project(3.0, -0.5, 1.5, 3.0) == (3.0, -0.5)
    assert line.project(-1.0, 0.2, -1.0, 0.5) == (-1.0, 0.2)


@given(ang=st.floats(0.1, 1.0), dist=st.floats(0.3, 3.0))
def test_lookahead_on_a_circle_is_the_chord_end(ang, dist):
    line = _circle()
    px, py = R * math.cos(ang), R * math.sin(ang)
    tx, ty = line.lookahead(px, py, R * ang, dist)
    assert math.isclose(math.hypot(tx - px, ty - py), dist, rel_tol=1e-9)
    # the chord of length dist spans the angle 2 asin(dist / 2R) ahead
    expect = ang + 2.0 * math.asin(dist / (2.0 * R))
    got = math.atan2(ty, tx)
    assert math.isclose(got, expect, abs_tol=DS**2 / (8 * R) / dist + 1e-9)


def test_lookahead_past_the_end_follows_the_last_piece():
    line = Polyline([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.0, 0.0, 0.0])
    assert line.lookahead(1.5, 0.0, 1.5, 1.0) == (2.5, 0.0)
    # a point far off the path: the target is the projection itself
    assert line.lookahead(1.0, 5.0, 1.0, 1.0) == (1.0, 0.0)


@given(
    radius=st.floats(2.0, 50.0),
    turn=st.floats(0.05, 1.5),
    psi=st.floats(-math.pi, math.pi),
    left=st.sampled_from([1, -1]),
    direction=st.sampled_from([1, -1]),
)
def test_pursuit_arc_through_a_point_of_the_circle(radius, turn, psi, left, direction):
    # the circle tangent to the heading at the origin, centre on the left (left = 1);
    # driving `direction` along it the rear axle turns by `turn`
    cx, cy = -left * radius * math.sin(psi), left * radius * math.cos(psi)
    phi = math.atan2(-cy, -cx) + left * direction * turn
    target = (cx + radius * math.cos(phi), cy + radius * math.sin(phi))
    c = pursuit_curvature((0.0, 0.0, psi), target, direction)
    # the steering curvature tan(delta) / l of that circle: positive with its centre on
    # the left, in either direction (the path's geometric curvature)
    assert math.isclose(c, left / radius, rel_tol=1e-9)
