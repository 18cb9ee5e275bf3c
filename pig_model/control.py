"""PI speed controller for an active bypass valve: the law the SpeedController FMU wraps.

It is reverse-acting: a PIG slower than the set-point needs a smaller hole.
Anti-windup by clamped integration: the integral stops where the valve
reaches the limit the error pushes it into (a plain freeze of the whole
step's integration would hold the valve short of the limit, with a lasting
speed error, whenever one step's integral would cross it). The law has direct
feed-through: its opening at the start is already ``clamp(d_initial - kp e)`` for the
speed measured then (:meth:`PIController.start`), not ``d_initial`` until the
first update, which a co-simulation would hand the PIG one communication step
late, while it launches. Defaults (gains, valve limits, the law's bias
``d_initial``) come from :mod:`pig_model.parameters`.
"""

from __future__ import annotations

from dataclasses import dataclass

from pig_model import parameters
from pig_model.checks import check_number

__all__ = ["PIController"]


@dataclass
class PIController:
    """``d = clamp(d_initial - kp e - I, d_min, d_max)``, ``dI/dt = ki e``, ``e = set_point - v``.

    Parameters
    ----------
    set_point : float
        Target PIG speed [m/s].
    kp : float
        Proportional gain [m per m/s].
    ki : float
        Integral gain [m per (m/s) s].
    d_min, d_max : float
        Valve limits on the bypass diameter [m].
    d_initial : float
        The law's bias [m]: the opening at no speed error and no integral (and the output until
        :meth:`start` or the first :meth:`update`).
    """

    set_point: float
    kp: float = parameters.CONTROLLER_KP
    ki: float = parameters.CONTROLLER_KI
    d_min: float = parameters.VALVE_D_MIN
    d_max: float = parameters.VALVE_D_MAX
    d_initial: float = parameters.VALVE_D_INITIAL
    integral: float = 0.0
    output: float = 0.0

    def __post_init__(self) -> None:
        """Check the gains and limits.

        Raises
        ------
        ValueError
            Naming the field, its value and what is allowed.
        """
        check_number("set_point", self.set_point, "m/s")
        check_number("kp", self.kp, "m per m/s", low=0.0)
        check_number("ki", self.ki, "m per m", low=0.0)
        check_number("d_min", self.d_min, "m", low=0.0, low_open=True)
        check_number("d_max", self.d_max, "m", low=self.d_min, low_open=True)
        if not self.d_min <= self.d_initial <= self.d_max:
            raise ValueError(f"d_initial = {self.d_initial!r} m: must lie in [d_min, d_max] = "
                             f"[{self.d_min!r}, {self.d_max!r}] m")
        self.output = self.d_initial

    def start(self, speed: float) -> float:
        """The opening [m] at the start for a measured ``speed`` [m/s]: the law with no integral yet,
        ``clamp(d_initial - kp e, d_min, d_max)`` (an :meth:`update` over no time)."""
        return self.update(speed, 0.0)

    def update(self, speed: float, dt: float) -> float:
        """New bypass diameter [m] after a step ``dt`` [s] for a measured ``speed`` [m/s].

        Anti-windup: the integral moves with the error only as far as puts
        the valve at the limit the error drives it towards, and is held
        where the proportional part alone already saturates the valve.
        """
        e = self.set_point - speed
        proportional = self.d_initial - self.kp * e
        trial = self.integral + self.ki * e * dt
        if e > 0 and proportional - trial < self.d_min:  # closing beyond d_min
            trial = min(trial, max(self.integral, proportional - self.d_min))
        elif e < 0 and proportional - trial > self.d_max:  # opening beyond d_max
            trial = max(trial, min(self.integral, proportional - self.d_max))
        self.integral = trial
        self.output = min(max(proportional - trial, self.d_min), self.d_max)
        return self.output
