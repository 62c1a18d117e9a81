"""Free-fall drop: objects end at rest on the table, without interpenetration, reproducibly."""

import dataclasses

import mujoco
import numpy as np
import pytest

from hgc.config import load_config
from hgc.objects import ObjectLibrary, build_library
from hgc.sim.drop import SettleError, scene_mjcf, settle

PENETRATION_TOLERANCE = 0.003  # m, deepest contact allowed between settled objects (soft contacts)


@pytest.fixture(scope="module")
def scene_setup(tmp_path_factory, repo_root):
    root = tmp_path_factory.mktemp("droplib")
    cfg = load_config(repo_root / "conf" / "smoke.yaml", ["objects.num_objects=8"])
    build_library(cfg, root, seed=0)
    lib = ObjectLibrary(root)
    return [lib.get(i) for i in lib.ids()], cfg.scenes


@pytest.mark.parametrize("layout", ["dense", "structured"])
def test_settled_objects_rest_on_the_table_without_interpenetration(scene_setup, layout):
    records, scfg = scene_setup
    scfg = dataclasses.replace(scfg, layout=layout, objects_per_scene=len(records))
    s = settle(records, scfg, np.random.default_rng(0))
    assert s.poses.shape == (len(records), 4, 4)
    assert np.all(np.abs(s.poses[:, :2, 3]) < scfg.table_half_extent) and np.all(s.poses[:, 2, 3] > 0)
    m = mujoco.MjModel.from_xml_string(scene_mjcf(records, s.poses, scfg.table_half_extent))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.ncon > 0  # resting objects touch the table
    assert d.contact.dist[: d.ncon].min() > -PENETRATION_TOLERANCE
    # At rest: a further second of simulation barely moves anything.
    mujoco.mj_step(m, d, nstep=500)
    moved = [np.linalg.norm(d.xpos[m.body(f"obj{i}").id] - s.poses[i, :3, 3]) for i in range(len(records))]
    assert max(moved) < 0.01


def test_same_seed_same_scene(scene_setup):
    records, scfg = scene_setup
    a = settle(records, scfg, np.random.default_rng(5))
    b = settle(records, scfg, np.random.default_rng(5))
    np.testing.assert_array_equal(a.poses, b.poses)
    c = settle(records, scfg, np.random.default_rng(6))
    assert not np.allclose(a.poses, c.poses)


def test_impossible_settle_names_the_settings(scene_setup):
    records, scfg = scene_setup
    scfg = dataclasses.replace(scfg, max_settle_time=0.05, max_resamples=1)
    with pytest.raises(SettleError, match="scenes.max_settle_time"):
        settle(records, scfg, np.random.default_rng(0))
