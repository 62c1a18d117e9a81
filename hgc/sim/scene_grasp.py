"""Executing a grasp in a cluttered scene and lifting (the evaluation protocol of the paper).

The scene (table + objects at their settled poses, real gravity along world -z) and the
hand share one model. One execution, from the settled state:

1. hand at the palm pose, joints at the type's initial preset; a short settle
   (``SETTLE_STEPS``) with the hand held still;
2. close: servo targets = the grasp's joints (predicted or recorded) or the type's final
   preset, until the fingers stall (``hgc.sim.grasp_trial.close_until_stall``);
3. squeeze ``HOLD_SQUEEZE`` further along the closing direction, then lift the wrist by
   ``LIFT_HEIGHT`` over ``LIFT_STEPS`` and hold ``HOLD_STEPS``;
4. success if the target object rose more than ``LIFT_SUCCESS`` (paper: 0.2 m).

At most about 1000 steps per execution, as in the paper's evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hgc.hand import Hand
from hgc.sim.drop import scene_mjcf
from hgc.sim.grasp_trial import close_until_stall, squeeze_targets
from hgc.sim.hand_state import HandIndex, unstable

SETTLE_STEPS = 20  # steps with the open hand placed, before closing
LIFT_HEIGHT = 0.25  # m the wrist rises
LIFT_STEPS = 400  # 0.8 s: ~0.3 m/s, gentle enough for a friction grip
HOLD_STEPS = 100  # 0.2 s in the air after the lift
LIFT_SUCCESS = 0.2  # m the object must rise (paper: 0.2 m)
GRAVITY = 9.81  # m/s^2 along world -z
HAND_PARK = (0.0, 0.0, 2.0)  # m, where the hand waits between executions (out of the scene)
CHUNK = 10


@dataclass(frozen=True)
class LiftResult:
    success: bool
    lift: float  # m the target object rose
    joints: np.ndarray  # (20,) rad after closing
    steps: int
    contacts: int  # hand-target contacts after closing


class SceneGraspWorld:
    """The hand in a settled scene; executes grasps from the settled state each time.

    Args:
        records, poses: scene objects and their (m, 4, 4) object -> world poses at rest.
    """

    def __init__(self, hand: Hand, records: list, poses: np.ndarray, table_half_extent: float) -> None:
        self.hand = hand
        xml = scene_mjcf(records, poses, table_half_extent, hand=hand.mjcf_parts(pos=HAND_PARK))
        self.model = mujoco.MjModel.from_xml_string(xml)
        m = self.model
        m.opt.gravity[:] = (0.0, 0.0, -GRAVITY)
        self.num_objects = len(records)
        self.object_bodies = np.array([m.body(f"obj{i}").id for i in range(len(records))])
        self.idx = HandIndex.of(m, hand)
        self._start = mujoco.MjData(m)
        mujoco.mj_forward(m, self._start)

    def execute(self, d: mujoco.MjData, palm_pose: np.ndarray, type_index: int, target_object: int,
                joints: np.ndarray | None = None) -> LiftResult:
        """Grasp ``target_object`` (scene index) with the palm at ``palm_pose`` (4, 4, world).

        Args:
            joints: (20,) rad servo targets for closing; None = the type's final preset.
        """
        m, hand = self.model, self.hand
        gt = hand.grasp_type(type_index)
        mujoco.mj_copyData(d, m, self._start)
        idx = self.idx
        t = palm_pose[:3, 3]
        idx.place(d, palm_pose, gt.init)
        d.ctrl[idx.ctrl_index] = hand.actuator_targets(gt.init)
        mujoco.mj_forward(m, d)
        body = self.object_bodies[target_object]
        z0 = float(d.xpos[body, 2])
        mujoco.mj_step(m, d, nstep=SETTLE_STEPS)
        target = gt.final if joints is None else hand.couple(np.asarray(joints, dtype=float))
        d.ctrl[idx.ctrl_index] = np.clip(hand.actuator_targets(target), idx.ctrl_lo, idx.ctrl_hi)
        steps = SETTLE_STEPS + close_until_stall(m, d, idx.finger_dof)
        closed = hand.couple(d.qpos[idx.finger_qpos].copy())
        contacts = idx.contacts_with(m, d, body)
        d.ctrl[idx.ctrl_index] = squeeze_targets(hand, gt, closed, idx.ctrl_lo, idx.ctrl_hi)
        for k in range(0, LIFT_STEPS + HOLD_STEPS, CHUNK):
            frac = min(1.0, (k + CHUNK) / LIFT_STEPS)
            d.mocap_pos[0] = t + np.array([0.0, 0.0, LIFT_HEIGHT * frac])
            mujoco.mj_step(m, d, nstep=CHUNK)
            steps += CHUNK
        if unstable(d):
            return LiftResult(False, 0.0, closed, steps, contacts)
        lift = float(d.xpos[body, 2]) - z0
        return LiftResult(lift > LIFT_SUCCESS, lift, closed, steps, contacts)
