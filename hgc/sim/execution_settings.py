"""How cheaply an execution is simulated: the knobs that cost steps, and two named settings.

An execution (``hgc.sim.execution``, ``hgc.sim.scene_grasp``) runs the approach (~100
steps), the close until the fingers stall (150-300 steps: the servos settle
exponentially) and the lift and hold (500 steps for every grasp that keeps its object).
A profile of 1,000 label-stage executions in dense scenes (``benchmarks/scene_executions.py
--profile``) put 46% of the time in the close, 34% in the lift and hold, 19% in the
approach; inside ``mj_step`` 42% in collision and 39% in the constraint solve, with 35
contacts per step. Three levers cut it where the outcome does not move:

- **asleep_start**: the pile was never asleep. MuJoCo's default sleep tolerance is below
  the 0.03-0.05 m/s jitter of a settled pile under soft contacts, so every object and its
  ~45 contacts were simulated at every step. The objects now start each execution asleep
  (``mjSLEEP_INIT``) and wake when something awake touches them (the target when the hand
  does, then whatever rests on it); contacts per step fell to 16.
- **stall_speed**: the stall test waited for every joint below 0.05 rad/s; at 0.25 rad/s
  the fingers on the object have stopped all the same, and the squeeze that follows aims
  past the stall anyway.
- **decide_lift**: drops happen in the first 1-3 cm of the lift, and an object that has
  stopped slipping in the hand stays: the lift goes on at constant speed, the object sees
  gravity only. The lift ends there with the final rise predicted as the rise so far plus
  the wrist travel left, when that prediction lies clear of the success threshold by
  ``LIFT_DECISION_MARGIN``; closer calls run the whole lift.

Tried and left out (same benchmark, agreement with the reference on 400-600 executions):
a 30-step close ramp (no fewer steps, 93.5%), a 0.5 m/s approach (+3% speed, 93.8%),
stall speeds of 0.4 and 0.6 rad/s (no faster, 95.8 / 95.3%), hull vertices capped at 32
(+14%, 92.0%), a pyramidal cone (+21%, 83.3%), no hand self-collision (+2%), CG solver
(slower), a sparse or dense Jacobian, looser CCD (no change).

``reference`` keeps every phase at full length (the settings of every result before the
fast ones existed); ``fast`` is what the label stage uses (``scenes.execution``), the
evaluation keeps the reference. ``benchmarks/scene_executions.py`` runs the same
executions with both and reports their agreement.
"""

from __future__ import annotations

from dataclasses import dataclass

# An object counts as settled in the hand when its height follows the wrist's to within this
# speed for LIFT_SETTLED_CHUNKS checks in a row (0.01 m/s: 0.2 mm of slip per 20 ms check).
LIFT_SETTLED_SPEED = 0.01  # m/s
LIFT_SETTLED_CHUNKS = 3
# A decided lift's predicted rise must clear the success threshold by this much either way;
# closer calls run the whole lift. The hold after the lift costs up to 3-4 mm of rise (the
# weld sags when the wrist stops), and the slip left over is at most LIFT_SETTLED_SPEED *
# the remaining lift time (~6 mm): 1.5 cm covers both.
LIFT_DECISION_MARGIN = 0.015  # m
# MuJoCo's sleep tolerance for asleep_start (its default, 0.001, is below the 0.03-0.05 m/s
# jitter of a settled pile under soft contacts: no object ever fell asleep, every one of the
# ~45 pile contacts was solved at every step of every execution).
SLEEP_TOLERANCE = 0.01
# Never decide before the wrist has risen this far: the object must be off the table and
# carried, not still resting on a neighbour or the table edge.
LIFT_DECISION_MIN_RISE = 0.05  # m


@dataclass(frozen=True)
class ExecutionSettings:
    """The knobs of one execution's cost.

    stall_speed: rad/s, finger joints slower than this count as stalled (the close ends
        when all are, for ``hgc.sim.execution.STALL_STEPS``).
    decide_lift: end the lift once its outcome is decided (module docstring).
    asleep_start: the scene's objects start each execution asleep (MuJoCo's sleeping
        islands), each woken when something awake touches it, at a sleep tolerance of
        ``SLEEP_TOLERANCE`` (module docstring).
    approach_speed: m/s, the wrist along the approach axis; the contact checks keep their
        spacing in distance (``hgc.sim.execution.APPROACH_CHECK_TRAVEL``).
    close_ramp_steps: steps over which the servo targets move from the initial to the
        final preset (``hgc.sim.execution.close_until_stall``).
    """

    name: str
    stall_speed: float
    decide_lift: bool
    asleep_start: bool = False
    approach_speed: float = 0.25
    close_ramp_steps: int = 60

    def __post_init__(self) -> None:
        if not self.stall_speed > 0:
            raise ValueError(f"execution settings {self.name!r}: stall_speed must be > 0 rad/s, got {self.stall_speed}")
        if not 0 < self.approach_speed <= 2.0:
            raise ValueError(f"execution settings {self.name!r}: approach_speed must be in (0, 2] m/s")
        if self.close_ramp_steps < 1:
            raise ValueError(f"execution settings {self.name!r}: close_ramp_steps must be >= 1")


REFERENCE = ExecutionSettings(name="reference", stall_speed=0.05, decide_lift=False)
FAST = ExecutionSettings(name="fast", stall_speed=0.25, decide_lift=True, asleep_start=True)
EXECUTION_SETTINGS = {s.name: s for s in (REFERENCE, FAST)}


def execution_settings(name: str) -> ExecutionSettings:
    """The named settings (``scenes.execution``); KeyError names the known ones."""
    if name not in EXECUTION_SETTINGS:
        raise KeyError(f"unknown execution settings {name!r}; known: {', '.join(EXECUTION_SETTINGS)} "
                       "(scenes.execution)")
    return EXECUTION_SETTINGS[name]
