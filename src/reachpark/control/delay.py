"""Steering dead time in a lateral controller: the state when the command arrives.

A command issued now reaches the steering actuator only ``D`` seconds later (transport
delay of the steering bus and the power steering's own processing). A controller that
ignores it acts on a state that has already moved on: at 1 m/s a 60 ms delay is 6 cm
of travel on which the commands already in flight decide the steering. The remedy is
the Smith predictor's: predict the error state ``(e_lat, e_psi, delta)`` over the dead
time with the commands in flight (the controller's own, held at its sample time) and
the preview, solve the control problem from that predicted state and the preview
shifted by ``D``, and issue the result now; it then acts exactly when the model says.
(The alternative, augmenting the model with the ``ceil(D / dt)`` commands in flight,
makes the QP larger and needs ``D`` a multiple of ``dt``; the prediction does not.)

:class:`DeadTimePredictor` keeps the history and integrates the error model of
:mod:`reachpark.control.mpc` (kinematic heading rate ``v tan(delta + o) / l - v
kappa``, lateral rate ``v e_psi``, the actuator's first-order lag and rate limit) in
sub-steps of at most 10 ms. With ``D = 0`` it returns the request unchanged.

A dead time nobody measured: :class:`DeadTimeIdentifier` estimates ``D`` online from
the commanded against the measured steering angle, as production power-steering
controllers identify their actuator's response. Between two controller samples it
replays the actuator model (first-order lag, rate limit, Euler steps of 10 ms, from the
measured angle at the earlier sample) with the commands in flight for every candidate
``D`` on a 10 ms grid up to ``max_dead_time``, and keeps exponentially forgotten sums
of the squared misfit of the measured angle at the later sample. The estimate moves to
the best candidate only when that fits clearly better (sum below
``switch_ratio`` times the present one's), so without excitation (a straight drive, a
steady steering angle: all candidates fit alike) it stays where it was, at the
nominal ``D`` to begin with. The predictor then predicts over the estimate. Why
identification rather than a detuned, delay-robust feedback: with the right ``D`` the
Smith predictor recovers the known-delay accuracy exactly, while lower gains cost
accuracy at every delay, including none.

Examples
--------
Standing still, only the actuator moves: the command issued 40 ms ago (0.1 rad, after
0.0 before it) is still in flight for 20 of the next 60 ms.

>>> import numpy as np
>>> from reachpark.control.lateral import Preview
>>> p = DeadTimePredictor(0.06, dt=0.02, wheelbase=2.6, lag=0.1, max_rate=10.0)
>>> z = np.zeros(4)
>>> pv = Preview(z, z[:3], z, z, z, z)
>>> p.record(-0.02, 0.1)
>>> (e_lat, e_psi, delta), _ = p.predict(0.0, (0.0, 0.0, 0.0), pv)
>>> e_lat, e_psi, round(delta, 4)
(0.0, 0.0, 0.0181)
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from reachpark.control.lateral import Preview

__all__ = ["DeadTimeIdentifier", "DeadTimePredictor", "shift_preview"]


def shift_preview(preview: Preview, steps: float) -> Preview:
    """The preview ``steps`` control steps later (linear between the samples, the last
    sample held past the horizon).

    Examples
    --------
    >>> z = np.zeros(3)
    >>> p = shift_preview(Preview(np.array([0.0, 1.0, 2.0]), np.ones(2), z, z, z, z), 0.5)
    >>> p.s.tolist()
    [0.5, 1.5, 2.0]
    """
    if steps == 0.0:
        return preview
    n1 = len(preview.s)
    idx = np.arange(n1) + steps

    def at(a: np.ndarray) -> np.ndarray:
        return np.interp(idx[: len(a)], np.arange(len(a)), a)

    # the speed is per interval: interval k of the shifted preview starts at k + steps
    return Preview(
        s=at(preview.s),
        v=at(preview.v),
        kappa=at(preview.kappa),
        delta_ff=at(preview.delta_ff),
        e_lat_ff=at(preview.e_lat_ff),
        e_psi_ff=at(preview.e_psi_ff),
    )


class DeadTimePredictor:
    """Commands in flight over a steering dead time, and the state they lead to.

    Parameters
    ----------
    dead_time : float
        Nominal steering dead time ``D`` [s] (0: no prediction).
    dt : float
        The controller's sample time [s] (each command is held that long).
    wheelbase : float
        ``l`` [m].
    lag : float
        Time constant ``T`` of the steering actuator [s].
    max_rate : float
        Steering rate limit [rad/s].
    max_dead_time : float
        Longest dead time :meth:`set_dead_time` may set [s] (the command history kept).
    """

    __slots__ = ("_before", "_h", "_hist", "_l", "_lag", "_n", "_rate", "dead_time", "dt")

    def __init__(
        self,
        dead_time: float,
        dt: float,
        wheelbase: float,
        lag: float,
        max_rate: float,
        max_dead_time: float = 0.0,
    ) -> None:
        self.dead_time = float(dead_time)
        self.dt = float(dt)
        self._l = wheelbase
        self._lag = lag
        self._rate = max_rate
        self._n = 1
        self._h = 0.0
        self.set_dead_time(dead_time)
        # (issue time, command); commands older than D + dt are no longer in flight
        span = max(dead_time, max_dead_time)
        self._hist: deque[tuple[float, float]] = deque(maxlen=math.ceil(span / dt) + 3)
        self._before = 0.0  # the command before the first recorded one

    def set_dead_time(self, dead_time: float) -> None:
        """Predict over ``dead_time`` [s] from now on (an identified value)."""
        self.dead_time = float(dead_time)
        self._n = max(1, math.ceil(self.dead_time / 0.01 - 1e-9))
        self._h = self.dead_time / self._n

    def reset(self) -> None:
        """Forget the commands (at a new driving part; the actuator's measured angle
        then stands for the commands before)."""
        self._hist.clear()

    def record(self, t: float, u: float) -> None:
        """The command issued at time ``t`` (applied from ``t + D`` for ``dt``)."""
        self._hist.append((t, u))

    def command_at(self, t_cmd: float) -> float:
        """The command the actuator receives at ``t_cmd + D``: the last one issued at
        or before ``t_cmd`` (before the first recorded one: the measured angle then)."""
        return self._input(t_cmd)

    def _input(self, t_cmd: float) -> float:
        """The command the actuator receives at time ``t_cmd + D`` (the last one issued
        at or before ``t_cmd``)."""
        u = self._before
        for ti, ui in self._hist:
            if ti <= t_cmd + 1e-9:
                u = ui
            else:
                break
        return u

    def predict(
        self,
        t: float,
        state: tuple[float, float, float],
        preview: Preview,
        offset: float = 0.0,
        scale: float = 0.0,
        gain: float = 0.0,
    ) -> tuple[tuple[float, float, float], Preview]:
        """The error state ``(e_lat, e_psi, delta)`` at ``t + D`` and the preview
        shifted by ``D`` (the car's curvature ``(1 + gain) tan(delta + offset) / l``)."""
        if not self._hist:
            self._before = float(state[2])
        if self.dead_time <= 0.0:
            return state, preview
        e_lat, e_psi, delta = (float(x) for x in state)
        h, dt, lag, l = self._h, self.dt, self._lag, self._l
        gk = 1.0 + gain
        du = self._rate * h
        v, kap = preview.v, preview.kappa
        nv = len(v)
        for i in range(self._n):
            tau = (i + 0.5) * h  # midpoint of the sub-step
            u = self._input(t + tau - self.dead_time)
            j = min(int(tau / dt), nv - 1)
            vs = float(v[j]) * (1.0 + scale)
            f = tau / dt
            k0 = min(int(f), len(kap) - 2)
            kp = float(kap[k0] + (f - k0) * (kap[k0 + 1] - kap[k0]))
            e_lat += h * vs * math.sin(e_psi)
            e_psi += h * vs * (gk * math.tan(delta + offset) / l - kp)
            step = (u - delta) * (1.0 - math.exp(-h / lag)) if lag > 1e-9 else u - delta
            delta += min(max(step, -du), du)
        return (e_lat, e_psi, delta), shift_preview(preview, self.dead_time / dt)


class DeadTimeIdentifier:
    """Online estimate of the steering dead time from commanded vs measured steering.

    See the module docs for the method.

    Parameters
    ----------
    max_dead_time : float
        Largest candidate [s] (candidates every 10 ms from 0).
    lag : float
        Time constant ``T`` of the steering actuator [s].
    max_rate : float
        The actuator's rate limit [rad/s].
    initial : float
        Estimate before the data decide [s] (the nominal dead time).
    memory : float
        Forgetting time [s] of the misfit sums.
    switch_ratio : float
        The estimate moves when the best candidate's sum is below this fraction of the
        present one's.

    Examples
    --------
    A step of the command to 0.1 rad at t = 0, seen by an actuator 60 ms late:

    >>> import math
    >>> cmd = lambda t: 0.1 if t >= 0.0 else 0.0
    >>> def angle(t, D=0.06, T=0.1):
    ...     return 0.0 if t <= D else 0.1 * (1.0 - (1.0 - 0.01 / T) ** round((t - D) / 0.01))
    >>> ident = DeadTimeIdentifier(0.15, lag=0.1, max_rate=10.0)
    >>> for k in range(1, 8):
    ...     est = ident.observe(0.05 * k, angle(0.05 * k), cmd)
    >>> round(est, 2)
    0.06
    """

    STEP = 0.01

    __slots__ = ("_cands", "_cur", "_lag", "_last", "_mem", "_rate", "_ratio", "_sse", "estimate")

    def __init__(
        self,
        max_dead_time: float,
        lag: float,
        max_rate: float,
        initial: float = 0.0,
        memory: float = 2.0,
        switch_ratio: float = 0.7,
    ) -> None:
        n = round(max_dead_time / self.STEP)
        self._cands = [i * self.STEP for i in range(n + 1)]
        self._sse = [0.0] * (n + 1)
        self._lag = max(float(lag), self.STEP)
        self._rate = float(max_rate)
        self._mem = float(memory)
        self._ratio = float(switch_ratio)
        self._cur = min(range(n + 1), key=lambda i: abs(self._cands[i] - initial))
        self.estimate = float(initial)
        self._last: tuple[float, float] | None = None

    def restart(self) -> None:
        """Forget the last sample (the commands before it are no longer known)."""
        self._last = None

    def observe(self, t: float, angle: float, command_at) -> float:
        """Take the measured angle at ``t``; ``command_at(t')`` is the command issued
        at or before ``t'``. Returns the estimate [s]."""
        last, self._last = self._last, (t, angle)
        if last is None:
            return self.estimate
        t0, a0 = last
        nsub = round((t - t0) / self.STEP)
        if not 1 <= nsub <= 100:
            return self.estimate
        h, lag, du = self.STEP, self._lag, self._rate * self.STEP
        nc = len(self._cands)
        # the commands on the 10 ms grid from t0 - D_max to t
        us = [command_at(t0 + (m - (nc - 1)) * h + 1e-9) for m in range(nsub + nc)]
        lam = math.exp(-(t - t0) / self._mem)
        sse = self._sse
        mdu = -du
        for i in range(nc):
            a = a0
            # the rate-limited Euler steps (the same doubles as min(max(., -du), du))
            for u in us[nc - 1 - i : nc - 1 - i + nsub]:
                d = h * (u - a) / lag
                a += du if d > du else (mdu if d < mdu else d)
            e = a - angle
            sse[i] = lam * sse[i] + e * e
        best = min(range(nc), key=sse.__getitem__)
        if sse[best] < self._ratio * sse[self._cur]:
            self._cur = best
            self.estimate = self._cands[best]
        return self.estimate
