"""How the arm carries a closed grasp: the squeeze, and the wrist's path up (a scene execution's last stage).

After the fingers stall on the target (``hgc.sim.execution``) the hand squeezes and the arm lifts
the wrist ``LIFT_HEIGHT`` (``hgc.sim.scene_grasp``). Two motions, chosen per execution:

- ``smooth`` (what a real arm and hand run): the servo targets go ``HOLD_SQUEEZE`` (0.15 rad)
  past the stall; the wrist holds still for ``SQUEEZE_SETTLE_STEPS`` while the grip builds up,
  then rises on a minimum-jerk profile (position, velocity and acceleration continuous; peak
  acceleration ``MIN_JERK_PEAK`` x height / duration^2, 2.3 m/s^2 over 0.8 s), its target
  updated at every physics step.
- ``staircase`` (every result before it): the same squeeze, started with the lift; the wrist
  target moves ``LIFT_HEIGHT`` / (``LIFT_STEPS`` / ``CHUNK``) = 6.25 mm at once every ``CHUNK``
  steps, so the wrist weld (10 ms time constant) drives the hand in a 50 Hz staircase from rest.

The squeeze depth: a finger servo gives ``kp`` x (target - angle), capped at its force limit
(kp 8 N*m/rad, 1 N*m: the cap is reached 0.125 rad before the target). A deeper target keeps
the cap while the object shifts, but measured on the same 345 grasps (docs/execution.md) it
loses lifts: 0.3 rad past the stall 32.8%, 0.5 rad 26.1%, against 40.6% at 0.15 rad (parallel
extension 43% -> 19% at 0.5: the fingers that keep closing at the cap push the object out of
a pinch). ``ArmMotion.squeeze`` keeps it a setting of the motion.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from hgc.hand.mjcf import TIMESTEP
from hgc.sim.execution import CHUNK, HOLD_SQUEEZE

LIFT_HEIGHT = 0.25  # m the wrist rises
LIFT_STEPS = 400  # 0.8 s: ~0.3 m/s on average, gentle enough for a friction grip
# Steps the squeeze settles with the wrist still before the lift: 0.2 s, as a real arm waits for
# the hand's grip before it moves (measured alone, on the staircase: +1 point of lift, docs/execution.md).
SQUEEZE_SETTLE_STEPS = 100
MIN_JERK_PEAK = 5.7735  # peak |acceleration| of a minimum-jerk move = this x distance / duration^2 (10 / sqrt(3))

Profile = Literal["smooth", "staircase"]


def min_jerk(s: np.ndarray | float) -> np.ndarray | float:
    """The minimum-jerk fraction of a move at normalised time ``s`` in [0, 1] (clipped): 10s^3 - 15s^4 + 6s^5."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


@dataclass(frozen=True)
class ArmMotion:
    """What the hand and arm do from the stall to the end of the lift.

    name: ``smooth`` or ``staircase`` (``ARM_MOTIONS``).
    squeeze: rad past the stall angles the servo targets go, along the type's closing direction.
    settle_steps: steps the wrist holds still with the squeeze on before it rises (0: they start together).
    profile: ``smooth`` (minimum jerk, the target set every step) or ``staircase`` (a jump every ``CHUNK`` steps).
    lift_steps: steps of the rise itself; the rise is ``LIFT_HEIGHT``.
    """

    name: str
    squeeze: float
    settle_steps: int
    profile: Profile
    lift_steps: int = LIFT_STEPS

    def __post_init__(self) -> None:
        if not 0.0 <= self.squeeze <= 2.0:
            raise ValueError(f"arm motion {self.name!r}: squeeze must be in [0, 2] rad, got {self.squeeze}")
        if self.settle_steps < 0 or self.lift_steps < CHUNK:
            raise ValueError(f"arm motion {self.name!r}: settle_steps must be >= 0 and lift_steps >= {CHUNK}")
        if self.profile not in ("smooth", "staircase"):
            raise ValueError(f"arm motion {self.name!r}: profile must be smooth or staircase, got {self.profile!r}")

    def rise(self, step: int) -> float:
        """m the wrist target has risen ``step`` physics steps after the squeeze began (settle included):
        the obvious step-by-step definition, which :attr:`rises` tabulates."""
        k = step - self.settle_steps
        if k <= 0:
            return 0.0
        if self.profile == "staircase":  # the target of chunk n is set at its start and holds for CHUNK steps
            chunk_end = (int(np.ceil(k / CHUNK))) * CHUNK
            return LIFT_HEIGHT * min(1.0, chunk_end / self.lift_steps)
        return LIFT_HEIGHT * float(min_jerk(k / self.lift_steps))

    @cached_property
    def rises(self) -> np.ndarray:
        """(settle_steps + lift_steps,) float m: :meth:`rise` of steps 1, 2, ... to the top, tabulated
        once per motion (every execution reads it at every step). Non-decreasing."""
        return np.array([self.rise(k) for k in range(1, self.settle_steps + self.lift_steps + 1)])

    @property
    def peak_acceleration(self) -> float:
        """m/s^2 of the commanded wrist path (smooth; the staircase's is unbounded: a jump per chunk)."""
        if self.profile == "staircase":
            return float("inf")
        return MIN_JERK_PEAK * LIFT_HEIGHT / (self.lift_steps * TIMESTEP) ** 2


SMOOTH = ArmMotion(name="smooth", squeeze=HOLD_SQUEEZE, settle_steps=SQUEEZE_SETTLE_STEPS, profile="smooth")
STAIRCASE = ArmMotion(name="staircase", squeeze=HOLD_SQUEEZE, settle_steps=0, profile="staircase")
ARM_MOTIONS = {a.name: a for a in (SMOOTH, STAIRCASE)}


def arm_motion(name: str) -> ArmMotion:
    """The named motion (``scenes.arm``); KeyError names the known ones."""
    if name not in ARM_MOTIONS:
        raise KeyError(f"unknown arm motion {name!r}; known: {', '.join(ARM_MOTIONS)} (scenes.arm)")
    return ARM_MOTIONS[name]
