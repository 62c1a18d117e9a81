"""Free-fall drop: objects end at rest on the table, without interpenetration, reproducibly;
dense scenes are piles, structured ones keep objects apart, views see mostly objects."""


import mujoco
import numpy as np
import pytest

from hgc.config import ConfigError, load_config
from hgc.geometry.pinhole import Intrinsics
from hgc.objects import ObjectLibrary, build_library
from hgc.perception.depth_cloud import crop_region, crop_workspace, depth_to_points
from hgc.sim.camera import DepthRenderer, sample_camera_poses
from hgc.sim.drop import (
    SettleError,
    bin_half_extent,
    bounding_radius,
    crop_half_extent,
    initial_poses,
    region_half_extent,
    scene_mjcf,
    settle,
)

PENETRATION_TOLERANCE = 0.003  # m, deepest contact allowed between settled objects (soft contacts)
ON_TABLE = 0.005  # m, an object whose lowest point is higher than this rests on other objects
MIN_OBJECT_SHARE = 0.4  # share of cropped view points on objects in a dense scene (issue 7)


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
    scfg = scfg.replace(layout=layout, objects_per_scene=len(records))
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


@pytest.mark.parametrize("layout", ["dense", "structured"])
def test_same_seed_same_scene(scene_setup, layout):
    records, scfg = scene_setup
    scfg = scfg.replace(layout=layout, region_jitter=0.05)
    a = settle(records, scfg, np.random.default_rng(5))
    b = settle(records, scfg, np.random.default_rng(5))
    np.testing.assert_array_equal(a.poses, b.poses)
    np.testing.assert_array_equal(a.centre, b.centre)
    c = settle(records, scfg, np.random.default_rng(6))
    assert not np.allclose(a.poses, c.poses)


def _settled_model(records, s, scfg):
    m = mujoco.MjModel.from_xml_string(scene_mjcf(records, s.poses, scfg.table_half_extent))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


def _object_pairs_in_contact(m, d, n):
    bodies = {m.body(f"obj{i}").id: i for i in range(n)}
    pairs = set()
    for c in d.contact[: d.ncon]:
        a, b = (bodies.get(int(m.geom_bodyid[g])) for g in (c.geom1, c.geom2))
        if a is not None and b is not None and a != b:
            pairs.add((min(a, b), max(a, b)))
    return pairs


def _footprints(records, poses):
    """(m, 2) low and high x, y corners of each object's collision parts, world frame."""
    pts = [np.concatenate([np.asarray(p.vertices) for p in r.convex_parts]) @ T[:3, :3].T + T[:3, 3]
           for r, T in zip(records, poses, strict=True)]
    return np.array([p[:, :2].min(0) for p in pts]), np.array([p[:, :2].max(0) for p in pts]), \
        np.array([p[:, 2].min() for p in pts])


def test_dense_layout_is_a_pile(scene_setup):
    records, scfg = scene_setup
    scfg = scfg.replace(layout="dense", objects_per_scene=len(records))
    s = settle(records, scfg, np.random.default_rng(0))
    assert np.array_equal(s.centre, [0.0, 0.0]) and np.array_equal(s.target, [0.0, 0.0, 0.0])
    half = region_half_extent(scfg)
    inside = np.abs(s.poses[:, :2, 3] - s.centre).max(axis=1) <= half
    assert inside.mean() >= 0.75  # the pile stays in its square (an object may roll off it when the walls go)
    pairs = []  # objects touch: touching pairs in three drops (one drop may spread out)
    for drop in [s, *(settle(records, scfg, np.random.default_rng(k)) for k in (1, 2))]:
        m, d = _settled_model(records, drop, scfg)
        pairs.append(len(_object_pairs_in_contact(m, d, len(records))))
    assert np.median(pairs) >= len(records) // 2, pairs
    _, _, lowest = _footprints(records, s.poses)
    assert (lowest > ON_TABLE).any()  # at least one object rests on (leans against) others, not on the table
    assert s.crop_half_extent == pytest.approx(min(scfg.crop_extent / 2, half + scfg.crop_margin))


def test_structured_layout_keeps_objects_apart(scene_setup):
    records, scfg = scene_setup
    scfg = scfg.replace(layout="structured", objects_per_scene=len(records))
    s = settle(records, scfg, np.random.default_rng(0))
    m, d = _settled_model(records, s, scfg)
    assert not _object_pairs_in_contact(m, d, len(records))
    lo, hi, lowest = _footprints(records, s.poses)
    assert (lowest < ON_TABLE).all()  # each object rests on the table by itself
    overlap = np.all((lo[:, None] < hi[None]) & (hi[:, None] > lo[None]), axis=2)
    assert not overlap[~np.eye(len(records), dtype=bool)].any()  # footprints (x, y boxes) are disjoint
    half, slack = scfg.spread_extent / 2, 0.005  # slack: settling after the placement
    assert (lo >= s.centre - half - slack).all() and (hi <= s.centre + half + slack).all()
    assert s.crop_half_extent == pytest.approx(min(scfg.crop_extent / 2, half + scfg.crop_margin))


def test_region_jitter_moves_the_pile(scene_setup):
    records, scfg = scene_setup
    scfg = scfg.replace(layout="dense", region_jitter=0.1)
    s = settle(records, scfg, np.random.default_rng(3))
    assert np.abs(s.centre).max() <= 0.1 and np.abs(s.centre).max() > 0
    assert np.linalg.norm(np.median(s.poses[:, :2, 3], axis=0) - s.centre) < region_half_extent(scfg)


def test_dense_drop_poses_do_not_overlap_and_fit_the_bin(scene_setup):
    records, scfg = scene_setup
    records = records + records  # an object may appear more than once; a crowded bin stacks higher
    scfg = scfg.replace(layout="dense")
    centre = np.array([0.05, -0.02])
    for seed in range(5):
        poses = initial_poses(records, scfg, np.random.default_rng(seed), centre)
        r = np.array([bounding_radius(x) for x in records])
        c = poses[:, :3, 3]
        gap = np.linalg.norm(c[:, None] - c[None], axis=2) - (r[:, None] + r[None])
        assert gap[~np.eye(len(records), dtype=bool)].min() >= 0  # bounding spheres apart
        assert (np.abs(c[:, :2] - centre).max(axis=1) + r <= bin_half_extent(r, scfg) + 1e-9).all()
        assert (c[:, 2] - r >= scfg.drop_height[0] - 1e-9).all()


def test_region_settings_are_checked(scene_setup):
    _, scfg = scene_setup
    with pytest.raises(ConfigError, match="scenes.pile_extent"):
        scfg.replace(pile_extent=0.9)  # wider than the 0.8 m table
    with pytest.raises(ConfigError, match="scenes.spread_extent"):
        scfg.replace(region_jitter=0.2, spread_extent=0.45)
    with pytest.raises(ConfigError, match="scenes.crop_margin"):
        scfg.replace(crop_margin=-0.01)
    assert crop_half_extent(scfg.replace(crop_margin=1.0)) == scfg.crop_extent / 2


def test_dense_views_are_mostly_objects(scene_setup):
    """Cropped to the region, at least 40% of a dense scene's view points lie on objects (issue 7)."""
    records, scfg = scene_setup
    records = records + records[:2]  # ten objects, as in conf/default.yaml (measured 44-54% over 8 seeds)
    scfg = scfg.replace(layout="dense", objects_per_scene=len(records))
    rng = np.random.default_rng(1)
    s = settle(records, scfg, rng)
    m, d = _settled_model(records, s, scfg)
    is_object = np.isin(m.geom_bodyid, [m.body(f"obj{i}").id for i in range(len(records))])
    k = Intrinsics.from_fovy(160, 120, scfg.fovy)
    cams = sample_camera_poses(rng, 4, scfg.camera_distance, scfg.camera_elevation, target=s.target)
    on_object = []
    with DepthRenderer(m, k, backend="raycast", geom_groups=(0, 3)) as renderer:
        for cam in cams:
            depth, geom = renderer.render(d, cam)
            pts, pix = depth_to_points(depth, k, cam)
            keep = crop_workspace(pts, scfg.workspace) & crop_region(pts, s.centre, s.crop_half_extent)
            on_object.append(is_object[geom.ravel()[pix[keep]]].mean())
    assert np.mean(on_object) >= MIN_OBJECT_SHARE


def test_impossible_settle_names_the_settings(scene_setup):
    records, scfg = scene_setup
    scfg = scfg.replace(max_settle_time=0.05, max_resamples=1)
    with pytest.raises(SettleError, match="scenes.max_settle_time"):
        settle(records, scfg, np.random.default_rng(0))
