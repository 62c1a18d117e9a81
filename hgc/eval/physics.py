"""What each evaluation protocol (``evaluate.mode``) sets on a scene world before it executes grasps:
the arm motion, the objects' masses, the contact friction, the finger servos.

- ``approach``: ours (guarded approach, close to the grasp's joints), the smooth arm, as built;
- ``approach_staircase``: the same with the staircase arm (every result before the smooth one);
- ``placed``: the paper's (placed, closed toward the final preset + 0.2 rad), the staircase arm
  (its code squeezes and lifts together), as built;
- ``paper_sim``: as ``placed``, with the paper's public simulator's finger servos and medium
  viscosity, any object lifted counting (calibration only);
- ``dexgraspbench``: its triple and force test (``hgc.eval.dexgraspbench``), its own stages,
  its mass and friction.

``paper_sim`` is a calibration point, not a benchmark: the public scene of HGC-Net
(yimingli1998/hgc_net, ``assets/new_hand_lifting.xml``) drives the fingers with position servos
of gain ``PAPER_KP`` and force limit ``PAPER_FORCE`` (ours: 8 N*m/rad, 1 N*m; the real hand's
fingertips give about 10 N), damps the finger joints by ``PAPER_JOINT_DAMPING``, sets MuJoCo's
medium viscosity to ``PAPER_VISCOSITY`` and counts an attempt as lifted when *any* object rose
more than 0.2 m. Run beside ``placed`` it tells how much of the gap to the paper's 71.9% is
its simulator and how much the method.
"""

from __future__ import annotations

import numpy as np

from hgc.eval.dexgraspbench import FRICTION as DEXGRASPBENCH_FRICTION
from hgc.eval.dexgraspbench import MASS as DEXGRASPBENCH_MASS
from hgc.sim.arm import SMOOTH, STAIRCASE, ArmMotion
from hgc.sim.materials import set_friction, set_mass

MODES = ("approach", "approach_staircase", "placed", "paper_sim", "dexgraspbench")
# The arm motion of each mode (dexgraspbench drives its own stages and ignores it).
MODE_ARM: dict[str, ArmMotion] = {"approach": SMOOTH, "approach_staircase": STAIRCASE, "placed": STAIRCASE,
                                  "paper_sim": STAIRCASE, "dexgraspbench": STAIRCASE}
PLACED_MODES = ("placed", "paper_sim")  # no approach, closed toward the final preset + 0.2 rad
PAPER_KP = 2000.0  # N*m/rad, every finger servo of the public scene
PAPER_FORCE = 5.0  # N*m, their force limit
PAPER_JOINT_DAMPING = 0.2  # N*m*s/rad, its finger joints' default
PAPER_VISCOSITY = 1.0  # Pa*s, MuJoCo's medium viscosity in its <option>


def check_mode(mode: str) -> None:
    """ValueError naming the setting when ``mode`` is not a protocol."""
    if mode not in MODES:
        raise ValueError(f"evaluation mode {mode!r}: use one of {', '.join(MODES)} (evaluate.mode)")


def protocol_physics(world, mode: str, friction: float | None = None) -> None:
    """Set a scene world's (``SceneGraspWorld``) arm motion, masses, friction and servos for a protocol.

    ``dexgraspbench``: every object ``hgc.eval.dexgraspbench.MASS``, hand and object geoms its
    friction; ``paper_sim``: the public simulator's finger servos, damping and viscosity; the
    other modes keep the built physics. ``friction`` (``evaluate.friction``), if given, then sets
    the sliding friction of the hand's and the objects' geoms.
    """
    check_mode(mode)
    m = world.model
    world.arm = MODE_ARM[mode]
    hand_geoms = np.flatnonzero(world.idx.hand_body[m.geom_bodyid])
    object_geoms = np.flatnonzero(np.isin(m.geom_bodyid, world.object_bodies))
    geoms = np.concatenate([hand_geoms, object_geoms])
    if mode == "dexgraspbench":
        set_mass(m, world.object_bodies, DEXGRASPBENCH_MASS)
        set_friction(m, geoms, *DEXGRASPBENCH_FRICTION)
    if mode == "paper_sim":
        paper_servos(world)
    if friction is not None:
        set_friction(m, geoms, friction)


def paper_servos(world) -> None:
    """The finger servos, joint damping and medium viscosity of HGC-Net's public scene (module docstring)."""
    m, idx = world.model, world.idx
    a = idx.ctrl_index
    m.actuator_gainprm[a, 0] = PAPER_KP
    m.actuator_biasprm[a, 1] = -PAPER_KP
    m.actuator_forcerange[a] = (-PAPER_FORCE, PAPER_FORCE)
    m.dof_damping[idx.finger_dof] = PAPER_JOINT_DAMPING
    m.opt.viscosity = PAPER_VISCOSITY
