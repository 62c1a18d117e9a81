"""The hand plus every object family in one MuJoCo world: 2 s of random control, no warnings."""

import mujoco
import numpy as np
import pytest

from hgc.config import FAMILIES
from hgc.grasps.synthesis import make_world
from hgc.hand import load_hand
from hgc.objects import ObjectLibrary, build_library
from hgc.objects.plan import plan_library


@pytest.fixture(scope="module")
def one_per_family(tmp_path_factory, repo_root):
    from hgc.config import load_config

    cfg = load_config(repo_root / "conf" / "smoke.yaml", [f"objects.num_objects={len(FAMILIES)}",
                                                           f"objects.families=[{', '.join(FAMILIES)}]"])
    root = tmp_path_factory.mktemp("families")
    build_library(cfg, root, seed=0)
    lib = ObjectLibrary(root)
    return [lib.get(s.object_id) for s in plan_library(cfg, 0)]


def test_every_family_with_the_hand_steps_cleanly(one_per_family):
    hand = load_hand()
    assert sorted({r.family for r in one_per_family}) == sorted(FAMILIES)
    rng = np.random.default_rng(0)
    for rec in one_per_family:
        world = make_world(hand, rec)
        m = world.model
        d = mujoco.MjData(m)
        m.opt.gravity[:] = (0, 0, -9.81)  # the object falls past / onto the hand
        d.mocap_pos[0] = (0.0, -0.05, 0.0)  # palm just beside the object
        lo, hi = m.actuator_ctrlrange.T
        for _ in range(int(2.0 / m.opt.timestep) // 50):
            d.ctrl[:] = rng.uniform(lo, hi)
            mujoco.mj_step(m, d, nstep=50)
        bad = [mujoco.mjtWarning(i).name for i in range(len(d.warning)) if d.warning[i].number]
        assert not bad, f"{rec.object_id}: {bad}"
        assert np.isfinite(d.qpos).all()


PENETRATION_LIMIT = 0.002  # m, the bound on the closed hand at its stored pose + joints
TRIALS_PER_FAMILY = 60


def _static_penetration(world, d, palm_pose, joints) -> float:
    """m, deepest hand-object contact with the hand placed (not simulated) at the stored pair."""
    mujoco.mj_resetData(world.model, d)
    world.idx.place(d, palm_pose, joints)
    mujoco.mj_forward(world.model, d)
    other, dist = world.idx.hand_contacts(world.model, d)
    mine = dist[other == world.object_body]
    return float(max(0.0, -mine.min())) if len(mine) else 0.0


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_stored_grasps_do_not_penetrate_their_object_on_every_family(one_per_family):
    """The stored (palm pose, joints) pair is the stall state: placed against the object at
    its reference pose, no finger sinks 2 mm into it (MuJoCo contact depth, no stepping)."""
    from hgc.config import load_config
    from hgc.grasps.synthesis import plan_trials

    hand = load_hand()
    cfg = load_config(None, ["grasps.points_per_object=32", "grasps.angles=4"])
    rng = np.random.default_rng(0)
    for rec in one_per_family:
        plan = plan_trials(hand, rec, cfg.grasps, seed=0)
        pick = np.sort(rng.choice(len(plan.candidates), TRIALS_PER_FAMILY, replace=False))
        c = plan.candidates.select(pick)
        world = make_world(hand, rec)
        res = world.run_many(c.palm_poses(), c.type)
        closed = [r for r in res if r.outcome not in ("no_contact", "collision", "unstable")]
        assert closed, f"{rec.family}: no trial closed on the object"
        d = mujoco.MjData(world.model)
        worst = max(_static_penetration(world, d, r.palm_in_object, r.joints) for r in closed)
        assert worst < PENETRATION_LIMIT, f"{rec.family}: stored grasp {worst * 1000:.1f} mm inside the object"
