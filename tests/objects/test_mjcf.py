"""MJCF snippets: inline meshes, explicit inertia, contact settings; objects stack without warnings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hgc.objects.mjcf import object_mjcf, scene_xml


def test_body_carries_the_record_mass_inertia_and_contact_settings(library):
    rec = library.get("bottle_000")
    asset, body = object_mjcf(rec, "bottle", pos=(0.0, 0.0, 0.3), visual=True)
    assert asset.count("<mesh ") == rec.num_parts + 1 and 'file=' not in asset
    xml = f"<mujoco><asset>{asset}</asset><worldbody>{body}</worldbody></mujoco>"
    m = mujoco.MjModel.from_xml_string(xml)
    b = m.body("bottle")
    assert m.body_mass[b.id] == pytest.approx(rec.mass)
    assert np.sort(m.body_inertia[b.id]) == pytest.approx(np.sort(np.linalg.eigvalsh(rec.inertia)), rel=1e-6)
    assert np.allclose(m.body_ipos[b.id], 0.0, atol=1e-9)
    parts = [m.geom(f"bottle_part{i:03d}") for i in range(rec.num_parts)]
    assert all(m.geom_condim[g.id] == 4 for g in parts)
    assert np.allclose(m.geom_friction[parts[0].id], [1.0, 0.005, 0.0001])
    vis = m.geom("bottle_visual")
    assert m.geom_contype[vis.id] == 0 and m.geom_conaffinity[vis.id] == 0
    assert m.njnt == 1 and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE


def test_objects_dropped_on_each_other_settle_without_warnings(library):
    recs = [library.get(i) for i in ("box_000", "mug_000", "torus_000", "banana_000")]
    z = np.cumsum([r.extents.max() + 0.01 for r in recs])
    model = mujoco.MjModel.from_xml_string(scene_xml(recs, [(0.0, 0.0, zi) for zi in z]))
    data = mujoco.MjData(model)
    for _ in range(1500):
        mujoco.mj_step(model, data)
    assert all(data.warning[i].number == 0 for i in range(len(data.warning)))
    assert np.all(np.isfinite(data.qpos)) and np.abs(data.qvel).max() < 1.0
