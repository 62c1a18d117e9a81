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
