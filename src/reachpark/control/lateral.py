"""The lateral-controller interface: what the tracking loop hands a path tracker and
what it gets back.

A lateral controller turns the tracking state of one control sample into a steering
command. The loop (:mod:`reachpark.simulation.tracking`) owns the reference, the
projection onto it, the speed control and the phases (drive, stop, standstill
steering); a controller only steers. Every controller (the OSQP MPC, the baselines, a
user's own) implements the small :class:`LateralController` protocol and is created by
name through :mod:`reachpark.control.registry`.

Sign conventions (those of the MPC's error model; angles counter-clockwise positive,
in the parking frame):

* ``e_lat`` is the signed distance of the rear-axle centre from the plan, positive
  *left of the plan's heading* (the direction the car's nose points on the plan, in
  reverse too);
* ``e_psi = psi - psi_plan`` (wrapped to (-pi, pi]): positive when the car is turned
  counter-clockwise from the plan;
* ``direction`` is +1 driving forward, -1 in reverse; the speed ``v`` is signed
  (negative in reverse);
* the steering angle (``steer``, :attr:`LateralCommand.steer`, ``delta_ff``) is
  positive to the left: driving forward it turns the heading counter-clockwise
  (``dpsi/dt = v tan(steer) / l``), in reverse clockwise;
* curvature is the plan's geometric curvature ``dpsi/ds``.

::

         plan heading (nose) ->  +x
                 ^ +y (left)
                 |      car, e_lat > 0, e_psi > 0
                 |        __/
     ------------+-------/--/----------  plan
                 |
    forward (direction = +1): both errors call for steering right (steer < 0)
    reverse (direction = -1): e_lat still calls for steer < 0, e_psi for steer > 0

So a proportional law is ``steer = delta_ff - k_lat e_lat - direction k_psi e_psi``
(``k_lat, k_psi > 0``): per metre travelled the lateral error then obeys
``e'' + (k_psi / l) e' + (k_lat / l) e = 0`` in both directions. Flipping the lateral
term with ``direction`` as well (``-direction (k_lat e_lat + k_psi e_psi)``) is stable
forward but unstable in reverse. ``examples/proportional_controller`` is this law as a
plugin, tested on the six scenarios (``tests/control/test_proportional_example.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from reachpark.control.feedforward import SegmentReference

__all__ = ["LateralCommand", "LateralController", "LateralRequest", "Preview"]


@dataclass(frozen=True, eq=False)
class Preview:
    """The reference over a controller's horizon, sampled at its control steps.

    Attributes
    ----------
    s : ndarray, shape (N + 1,)
        Predicted arc length along the driving part [m].
    v : ndarray, shape (N,)
        Predicted signed speed per interval [m/s].
    kappa : ndarray, shape (N + 1,)
        Plan curvature [1/m].
    delta_ff : ndarray, shape (N + 1,)
        Feedforward front-wheel angle [rad].
    e_lat_ff, e_psi_ff : ndarray, shape (N + 1,)
        Feedforward lateral and heading offsets from the plan [m, rad].
    """

    s: NDArray[np.float64]
    v: NDArray[np.float64]
    kappa: NDArray[np.float64]
    delta_ff: NDArray[np.float64]
    e_lat_ff: NDArray[np.float64]
    e_psi_ff: NDArray[np.float64]

    def delta_ff_ahead(self, steps: float) -> float:
        """The feedforward steering ``steps`` control steps ahead (linear between the
        samples, the last one past the horizon).

        Examples
        --------
        >>> z = np.zeros(3)
        >>> p = Preview(z, z[:2], z, np.array([0.0, 0.1, 0.2]), z, z)
        >>> round(p.delta_ff_ahead(1.5), 6), p.delta_ff_ahead(5.0)
        (0.15, 0.2)
        """
        d = self.delta_ff
        return float(np.interp(steps, np.arange(len(d)), d))


@dataclass(frozen=True, eq=False)
class LateralRequest:
    """The tracking state at one control sample.

    Attributes
    ----------
    t : float
        Simulated time [s].
    pose : (x, y, psi)
        Pose of the rear-axle centre the controller should act on (the estimator's
        output, or the raw measurement when there is no estimator).
    v : float
        Measured signed speed [m/s].
    steer : float
        Measured front-wheel angle [rad].
    direction : int
        +1 forward, -1 reverse (the driving part's gear).
    s : float
        Arc length of the projection on the driving part [m].
    e_lat : float
        Lateral error from the plan [m], positive left of the plan's heading (see the
        module's sign conventions).
    e_psi : float
        Heading error ``psi - psi_plan`` [rad], positive counter-clockwise.
    reference : SegmentReference
        The whole driving part (plan and feedforward on its arc-length grid), for
        controllers that look ahead geometrically (pure pursuit).
    preview : Preview
        The reference over the controller's horizon (see
        :attr:`LateralController.horizon`).
    offset, scale : float
        Estimated steering offset [rad] and speed-scale error.
    gain : float
        Estimated curvature gain error: the car turns by ``(1 + gain)`` times the
        model's curvature (0 unless the estimator estimates it).
    """

    t: float
    pose: tuple[float, float, float]
    v: float
    steer: float
    direction: int
    s: float
    e_lat: float
    e_psi: float
    reference: SegmentReference
    preview: Preview
    offset: float = 0.0
    scale: float = 0.0
    gain: float = 0.0


@dataclass(frozen=True)
class LateralCommand:
    """A controller's answer.

    Attributes
    ----------
    steer : float
        Front-wheel angle command [rad], positive to the left (turns the heading
        counter-clockwise forward, clockwise in reverse); the loop applies it through
        the actuator's lag and limits.
    source : str
        Where the command came from (``"mpc"``, ``"shifted"``, ``"feedforward"``,
        ``"lqr"``, ...); the loop counts them.
    solved : bool
        False where an optimiser did not converge and a fallback was used.
    solve_ms : float
        Wall time of the computation [ms].
    iterations : int
        Solver iterations (0 for closed-form laws).
    """

    steer: float
    source: str
    solved: bool = True
    solve_ms: float = 0.0
    iterations: int = 0


@runtime_checkable
class LateralController(Protocol):
    """What the tracking loop needs of a path tracker.

    Attributes
    ----------
    dt : float
        Control sample time [s]; an integer multiple of the plant step. The loop calls
        :meth:`command` every ``dt`` and holds the command in between.
    horizon : int
        Number of preview steps ``N`` the controller wants in
        :attr:`LateralRequest.preview` (0: only the present sample).
    """

    dt: float
    horizon: int

    def reset(self) -> None:
        """Forget the past (called at the start of every driving part)."""

    def command(self, request: LateralRequest) -> LateralCommand:
        """The steering command for one control sample."""
        ...
