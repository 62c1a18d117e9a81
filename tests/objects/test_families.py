"""Every procedural family: closed solid, sensible size and mass, exact convex parts, MuJoCo-ready."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh

from hgc.config import FAMILIES
from hgc.geometry.transforms import quat_to_matrix
from hgc.objects import ObjectSpec, build_object
from hgc.objects.families import make_family_shape
from hgc.objects.household import FAMILY_DENSITY, HOUSEHOLD_MASS
from hgc.objects.mjcf import scene_xml
from hgc.objects.plan import plan_library
from hgc.objects.record import MASS_FROM_DEFAULT, MASS_FROM_FAMILY
from hgc.rng import make_rng

GRASPABLE_THICKNESS = 0.09  # m: some side must fit between thumb and fingers
SIM_SECONDS = 2.0


@pytest.mark.parametrize("family", FAMILIES)
def test_family_builds_a_closed_graspable_solid(library, small_cfg, family):
    (oid,) = [i for i in library.ids() if library.meta(i)["family"] == family]
    rec = library.get(oid)
    m = rec.mesh
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    assert m.body_count == 1, "one connected shell (no internal membranes)"
    assert len(m.faces) <= 3000
    lo, hi = FAMILY_DENSITY[family]  # objects.masses: household (the default)
    assert rec.mass_source == MASS_FROM_FAMILY
    assert HOUSEHOLD_MASS[0] <= rec.mass <= HOUSEHOLD_MASS[1]
    assert lo - 1e-6 <= rec.mass / rec.volume <= hi + 1e-6 or rec.mass in HOUSEHOLD_MASS
    assert small_cfg.min_extent - 1e-9 <= m.extents.max() <= small_cfg.max_extent + 1e-9
    assert m.extents.min() <= GRASPABLE_THICKNESS
    assert np.abs(m.center_mass).max() < 1e-6, "object frame origin is the centre of mass"
    I = rec.inertia
    assert np.allclose(I, I.T) and np.all(np.linalg.eigvalsh(I) > 0)
    assert 1 <= rec.num_parts <= small_cfg.max_convex_parts
    for p in rec.convex_parts:
        assert p.is_watertight and p.volume > 0 and p.is_convex


@pytest.mark.parametrize("family", [f for f in FAMILIES if f != "blob"])
def test_exact_parts_union_is_the_mesh(family, small_cfg):
    shape = make_family_shape(family, make_rng(3, family), small_cfg)
    assert shape.parts is not None
    union = shape.parts[0] if len(shape.parts) == 1 else trimesh.boolean.union(shape.parts, engine="manifold")
    assert union.volume == pytest.approx(shape.mesh.volume, rel=1e-6)


@pytest.mark.parametrize("budget", [8, 12, 16])
def test_exact_parts_follow_the_budget(small_cfg, budget):
    cfg = small_cfg.replace(max_convex_parts=budget)
    for family in ("bowl", "torus", "banana") + (("mug",) if budget >= 10 else ()):
        assert len(make_family_shape(family, make_rng(0, family), cfg).parts) <= budget


def test_too_small_a_budget_falls_back_to_decomposition(small_cfg):
    cfg = small_cfg.replace(max_convex_parts=8, decomposition="hull")
    rec = build_object(ObjectSpec("mug_000", "mug", 1, "train"), cfg)
    assert rec.num_parts == 1 and rec.decomposition == "hull"


def test_sizes_vary_with_the_seed(small_cfg):
    a = make_family_shape("box", make_rng(0, "a"), small_cfg).mesh.extents
    b = make_family_shape("box", make_rng(0, "b"), small_cfg).mesh.extents
    assert not np.allclose(a, b)


@pytest.mark.parametrize("family", FAMILIES)
def test_family_settles_in_mujoco_without_warnings(library, family):
    (oid,) = [i for i in library.ids() if library.meta(i)["family"] == family]
    rec = library.get(oid)
    xml = scene_xml([rec], [(0.0, 0.0, rec.extents.max() / 2 + 0.05)])
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    assert model.body_mass[1] == pytest.approx(rec.mass)
    assert model.ngeom == 1 + rec.num_parts
    for _ in range(int(SIM_SECONDS / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert all(data.warning[i].number == 0 for i in range(len(data.warning)))
    assert np.all(np.isfinite(data.qpos))
    lowest = (rec.mesh.vertices @ _rot(data.qpos[3:7]).T)[:, 2].min() + data.qpos[2]
    assert abs(lowest) < 0.005, "the object rests on the ground plane"


def _rot(q):
    return quat_to_matrix(q)


def test_household_masses_span_real_objects_and_uniform_keeps_one_density(small_cfg):
    """Three objects of every family at household masses weigh from a few tens of grams to over
    half a kilogram, drawn the same for the same seed; masses: uniform gives objects.density."""
    cfg = small_cfg.model_copy(update={"num_objects": 3 * len(FAMILIES), "families": FAMILIES,
                                       "decomposition": "hull"})
    specs = plan_library(cfg, 7)
    masses = np.array([build_object(s, cfg).mass for s in specs])
    assert masses.min() <= 0.06 and masses.max() >= 0.6
    assert masses.max() <= HOUSEHOLD_MASS[1]
    again = build_object(specs[4], cfg)
    assert again.mass == masses[4]
    uniform = build_object(specs[4], cfg.model_copy(update={"masses": "uniform"}))
    assert uniform.mass_source == MASS_FROM_DEFAULT
    assert uniform.mass == pytest.approx(cfg.density * uniform.volume)
