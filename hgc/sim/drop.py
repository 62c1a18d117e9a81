"""Cluttered scenes by MuJoCo free fall: objects dropped on a table until they rest.

World frame = table frame: the table top is the plane z = 0 inside
``|x|, |y| <= table_half_extent``; the table is a box geom named ``table`` (group 0).
Objects are free bodies ``obj0 .. obj{m-1}`` in the order given.

A draw that does not settle within ``max_settle_time``, or where an object ends off the
table, is redrawn (``max_resamples`` times, then :class:`SettleError` names the settings
to change).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from hgc.config import ScenesConfig
from hgc.geometry import make_pose, matrix_to_quat, random_rotation
from hgc.hand.mjcf import OBJECT_CONAFFINITY, OBJECT_CONTYPE
from hgc.objects.mjcf import object_mjcf

TIMESTEP = 0.002  # s, as in the grasp trials
CHUNK = 25  # steps between settle checks (50 ms)
REST_TIME = 0.2  # s every object must stay below the settle speed to count as at rest
TABLE_THICKNESS = 0.02  # m, box below z = 0
# Rolling friction on the table (condim 6): without it a ball or a lying can rolls forever
# and the scene never settles (seen: a 6 cm ball kept 10 objects from settling in 6 draws).
TABLE_CONDIM = 6
TABLE_FRICTION = "1 0.005 0.002"  # sliding, torsional (m), rolling (m)
PLACEMENT_TRIES = 50  # random positions tried per object before stacking it higher
STRUCTURED_CLEARANCE = 0.01  # m, gap below each object's bounding sphere in the structured layout
FALLEN_Z = -0.05  # m: an object this far below the table top has fallen off
DENSE_SPREAD = 0.08  # m, std of the dense pile's horizontal positions around the centre


class SettleError(RuntimeError):
    """A scene could not be dropped to rest; the message names the settings to change."""


@dataclass(frozen=True)
class SettledScene:
    """Objects at rest: ``poses`` (m, 4, 4) float object -> world; ``seconds`` simulated."""

    object_ids: list[str]
    poses: np.ndarray
    seconds: float
    attempts: int


def scene_mjcf(records: Sequence, poses: np.ndarray, table_half_extent: float, extra_worldbody: str = "",
               extra_asset: str = "", visual: bool = False, option: str = "", hand=None) -> str:
    """A world with the table and free objects at ``poses`` (m, 4, 4) (object -> world).

    hand: optional ``hgc.hand.mjcf.HandMJCF`` fragments to include (hand, actuators, equalities).
    """
    assets, bodies = [extra_asset], []
    for i, (rec, T) in enumerate(zip(records, poses, strict=True)):
        a, b = object_mjcf(rec, f"obj{i}", pos=T[:3, 3], quat=matrix_to_quat(T[:3, :3]), visual=visual)
        assets.append(a)
        bodies.append(b)
    h = table_half_extent
    hand_default = f"<default>\n{hand.default}\n</default>" if hand else ""
    hand_body = hand.worldbody if hand else ""
    hand_tail = f"<actuator>\n{hand.actuator}\n</actuator>\n<equality>\n{hand.equality}\n</equality>" if hand else ""
    return f"""<mujoco model="scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="10" solver="Newton" {option}/>
  <size memory="32M"/>
  <visual><global offwidth="1280" offheight="960"/></visual>
  {hand_default}
  <asset>
{chr(10).join(assets)}
  </asset>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="table" type="box" size="{h} {h} {TABLE_THICKNESS / 2}" pos="0 0 {-TABLE_THICKNESS / 2}"
          contype="{OBJECT_CONTYPE}" conaffinity="{OBJECT_CONAFFINITY}" condim="{TABLE_CONDIM}"
          friction="{TABLE_FRICTION}" rgba="0.55 0.45 0.35 1" group="0"/>
{chr(10).join(bodies)}
{hand_body}
{extra_worldbody}
  </worldbody>
  {hand_tail}
</mujoco>
"""


def initial_poses(records: Sequence, cfg: ScenesConfig, rng: np.random.Generator) -> np.ndarray:
    """Random drop poses (m, 4, 4) whose bounding spheres do not overlap.

    dense: horizontal positions ~ N(0, DENSE_SPREAD) around the centre, heights in
    ``cfg.drop_height``; structured: a jittered grid over the middle of the table, each
    object just above the table (so it stays where it was put).
    """
    radii = np.array([0.5 * float(np.linalg.norm(r.extents)) for r in records])
    m = len(records)
    centers = np.zeros((m, 3))
    limit = cfg.table_half_extent * 0.7  # keep drops well inside the table edge
    if cfg.layout == "structured":
        side = int(np.ceil(np.sqrt(m)))
        cell = 2 * limit / side
        slots = rng.permutation(side * side)[:m]
        for i, s in enumerate(slots):
            gx, gy = divmod(int(s), side)
            jitter = rng.uniform(-0.15, 0.15, size=2) * cell
            centers[i, :2] = -limit + cell * (np.array([gx, gy]) + 0.5) + jitter
            centers[i, 2] = radii[i] + STRUCTURED_CLEARANCE
    else:
        for i in range(m):
            z = rng.uniform(*cfg.drop_height) + radii[i]
            for _ in range(PLACEMENT_TRIES):
                xy = np.clip(rng.normal(0.0, DENSE_SPREAD, size=2), -limit, limit)
                c = np.array([xy[0], xy[1], z])
                if all(np.linalg.norm(c - centers[j]) > radii[i] + radii[j] for j in range(i)):
                    break
                z += 0.02  # crowded: try a little higher
            centers[i] = c
    return np.stack([make_pose(random_rotation(rng), centers[i]) for i in range(m)])


def _object_poses(model: mujoco.MjModel, data: mujoco.MjData, m: int) -> np.ndarray:
    out = np.empty((m, 4, 4))
    for i in range(m):
        b = model.body(f"obj{i}").id
        out[i] = make_pose(data.xmat[b].reshape(3, 3), data.xpos[b])
    return out


def settle(records: Sequence, cfg: ScenesConfig, rng: np.random.Generator) -> SettledScene:
    """Drop ``records`` on the table and simulate until every object rests (or redraw)."""
    m = len(records)
    for attempt in range(1, cfg.max_resamples + 2):
        start = initial_poses(records, cfg, rng)
        model = mujoco.MjModel.from_xml_string(scene_mjcf(records, start, cfg.table_half_extent))
        data = mujoco.MjData(model)
        dofs = np.array([model.jnt_dofadr[model.body(f"obj{i}").jntadr[0]] for i in range(m)])
        vel_index = (dofs[:, None] + np.arange(6)[None]).reshape(-1)
        bodies = np.array([model.body(f"obj{i}").id for i in range(m)])
        rest_steps = int(REST_TIME / TIMESTEP)
        steps, still, max_steps = 0, 0, int(cfg.max_settle_time / TIMESTEP)
        while steps < max_steps:
            mujoco.mj_step(model, data, nstep=CHUNK)
            steps += CHUNK
            if data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                break  # unstable: redraw
            if np.any(data.xpos[bodies, 2] < FALLEN_Z):
                break  # an object fell off the table: redraw
            speed = np.abs(data.qvel[vel_index]).max()
            still = still + CHUNK if speed < cfg.settle_speed else 0
            if still >= rest_steps:
                poses = _object_poses(model, data, m)
                on_table = np.all(np.abs(poses[:, :2, 3]) < cfg.table_half_extent) and np.all(poses[:, 2, 3] > 0)
                if on_table:
                    return SettledScene([r.object_id for r in records], poses, steps * TIMESTEP, attempt)
                break  # something fell off: redraw
    raise SettleError(f"{m} objects did not come to rest on the table in {cfg.max_resamples + 1} draws; "
                      f"raise scenes.max_settle_time or scenes.settle_speed, lower scenes.objects_per_scene, "
                      f"or enlarge scenes.table_half_extent")
