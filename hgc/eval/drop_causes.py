"""Why a closed grasp drops its object: the contact state at the stall and a trace of the lift.

Measured for every execution whose fingers closed on the target (``benchmarks/drop_causes.py``):

- at the stall (:func:`stall_state`): the hand links that touch the target, whether the
  thumb does, and the **net force of the hand on the target along world z** beside the
  target's weight and the table's push. A hand that presses its object down into the
  table (net force well below zero) holds it only while the table pushes back: once
  lifted, the same squeeze pushes it out of the fingers (a wet bar of soap);
- during the lift (:class:`LiftTrace`, ``SceneGraspWorld.execute``'s ``on_lift``): how far
  the target slid and turned in the palm's frame before it let go, and how high it had
  risen when the last hand contact broke;
- step by step through the squeeze and lift (:class:`GripTrace`, ``benchmarks/lift_profile.py``):
  the palm's height (its acceleration), the object's, and the hand's grip on it.

Contact forces come from ``mujoco.mj_contactForce`` (contact frame, its normal from geom 0
to geom 1: the force on geom 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from hgc.geometry import rotation_angle
from hgc.sim.execution import WORLD_BODY, body_pose
from hgc.sim.hand_state import HandIndex

# N: a hand that pushes its target down harder than this (beyond the target's own weight)
# presses it into the table. A fingertip's servo force is ~10 N, so 1 N is a light push.
PRESS_DOWN = 1.0


def contact_forces_on(model: mujoco.MjModel, d: mujoco.MjData, body: int) -> tuple[np.ndarray, np.ndarray]:
    """Every active contact of ``body`` with another body: (other (C,) int body ids, force (C, 3) N,
    world frame, the force *on* ``body``)."""
    n = d.ncon
    if n == 0:
        return np.zeros(0, dtype=int), np.zeros((0, 3))
    b = model.geom_bodyid[d.contact.geom[:n]]
    rows = np.flatnonzero((b[:, 0] == body) != (b[:, 1] == body))
    other = np.where(b[rows, 0] == body, b[rows, 1], b[rows, 0])
    f6 = np.zeros(6)
    out = np.zeros((len(rows), 3))
    for k, r in enumerate(rows):
        mujoco.mj_contactForce(model, d, int(r), f6)
        world = d.contact.frame[r].reshape(3, 3).T @ f6[:3]  # on geom 1, world frame
        out[k] = world if b[r, 1] == body else -world
    return other, out


@dataclass(frozen=True)
class StallState:
    """The hand on its target when the fingers stalled (before the squeeze and lift).

    links: names of the hand links touching the target. thumb: a thumb link touches it.
    hand_z / table_z / others_z: N, net force along world z on the target from the hand, the
    table and other objects. weight: N, the target's weight.
    """

    links: tuple[str, ...]
    thumb: bool
    hand_z: float
    table_z: float
    others_z: float
    weight: float

    @property
    def presses_down(self) -> bool:
        """The hand pushes the target into the table by more than ``PRESS_DOWN``."""
        return self.hand_z < -PRESS_DOWN


def stall_state(model: mujoco.MjModel, d: mujoco.MjData, idx: HandIndex, body: int) -> StallState:
    """:class:`StallState` of the state ``d`` for the target ``body``."""
    other, force = contact_forces_on(model, d, body)
    hand = idx.hand_body[other]
    table = other == WORLD_BODY
    links = tuple(sorted({model.body(int(b)).name for b in other[hand]}))
    weight = float(model.body_subtreemass[body]) * float(-model.opt.gravity[2])
    return StallState(links, bool(idx.thumb_body[other].any()), float(force[hand, 2].sum()),
                      float(force[table, 2].sum()), float(force[~hand & ~table, 2].sum()), weight)


@dataclass
class LiftTrace:
    """Follows a target through the lift (pass :meth:`start` as ``on_stall``, :meth:`record` as ``on_lift``).

    slip_mm / turn_deg: the largest shift / turn of the target in the palm's frame while the
    hand still touched it, from where it sat at the stall. lost_at_mm: how high the
    target had risen above its stall height when the hand first lost it (None: never lost).
    """

    model: mujoco.MjModel
    idx: HandIndex
    z0: float = 0.0
    slip_mm: float = 0.0
    turn_deg: float = 0.0
    lost_at_mm: float | None = None
    _start: np.ndarray | None = field(default=None, repr=False)

    def _in_palm(self, d: mujoco.MjData, body: int) -> np.ndarray:
        return np.linalg.inv(body_pose(d, self.idx.palm_body)) @ body_pose(d, body)

    def start(self, d: mujoco.MjData, body: int) -> None:
        """Where the target sits in the palm (and its height) at the stall."""
        self._start = self._in_palm(d, body)
        self.z0 = float(d.xpos[body, 2])

    def record(self, d: mujoco.MjData, body: int, steps: int) -> None:
        m = self.idx
        rel = self._in_palm(d, body)
        if self._start is None:
            self._start = rel
        if self.lost_at_mm is not None:
            return
        if m.contacts_with(self.model, d, body) == 0:
            self.lost_at_mm = 1000.0 * (float(d.xpos[body, 2]) - self.z0)
            return
        turn = self._start[:3, :3].T @ rel[:3, :3]
        self.slip_mm = max(self.slip_mm, 1000.0 * float(np.linalg.norm(rel[:3, 3] - self._start[:3, 3])))
        self.turn_deg = max(self.turn_deg, float(np.degrees(rotation_angle(turn))))



@dataclass
class GripTrace:
    """The palm and the grip through the squeeze and lift, one row per physics step (pass
    :meth:`record` as ``SceneGraspWorld.execute``'s ``on_lift``).

    palm_z / target_z: m world heights; force: N, the magnitude of the hand's net contact force
    on the target (every hand contact summed as vectors); grip: N, the sum of those contacts'
    force magnitudes (what the fingers press with, whatever the direction).
    """

    model: mujoco.MjModel
    idx: HandIndex
    palm_z: list[float] = field(default_factory=list)
    target_z: list[float] = field(default_factory=list)
    force: list[float] = field(default_factory=list)
    grip: list[float] = field(default_factory=list)

    def record(self, d: mujoco.MjData, body: int, steps: int) -> None:
        other, f = contact_forces_on(self.model, d, body)
        mine = f[self.idx.hand_body[other]]
        self.palm_z.append(float(d.xpos[self.idx.palm_body, 2]))
        self.target_z.append(float(d.xpos[body, 2]))
        self.force.append(float(np.linalg.norm(mine.sum(axis=0))) if len(mine) else 0.0)
        self.grip.append(float(np.linalg.norm(mine, axis=1).sum()) if len(mine) else 0.0)

    def palm_acceleration(self, dt: float) -> np.ndarray:
        """(T,) m/s^2 the palm's vertical acceleration, central differences of its height (0 at the ends)."""
        z = np.asarray(self.palm_z)
        a = np.zeros_like(z)
        if len(z) > 2:
            a[1:-1] = (z[2:] - 2 * z[1:-1] + z[:-2]) / dt**2
        return a
