"""FCL collision objects from convex parts, including full containment."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hgc.objects.collision import collide, fcl_objects, min_distance


def _at(x=0.0, y=0.0, z=0.0):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def test_overlapping_objects_collide(library):
    mug, box = library.get("mug_000"), library.get("box_000")
    assert collide(fcl_objects(mug, _at()), fcl_objects(box, _at(0.02)))


def test_separated_objects_do_not_collide(library):
    mug, box = library.get("mug_000"), library.get("box_000")
    gap = 0.5 * (mug.extents.max() + box.extents.max()) * np.sqrt(3) + 0.01
    a, b = fcl_objects(mug, _at()), fcl_objects(box, _at(gap))
    assert not collide(a, b)
    assert min_distance(a, b) > 0.005


def test_object_fully_inside_another_collides(library):
    box, ball = library.get("box_000"), library.get("ball_000")
    scale = 0.3 * box.extents.min() / ball.extents.max()  # a bead well inside the box
    bead = replace(ball, convex_parts=[p.copy().apply_scale(scale) for p in ball.convex_parts])
    a, b = fcl_objects(box, _at()), fcl_objects(bead, _at(0.1 * box.extents[0]))
    assert collide(a, b)


def test_parts_follow_the_pose(library):
    rec = library.get("torus_000")
    T = _at(1.0, 2.0, 3.0)
    objs = fcl_objects(rec, T)
    assert len(objs) == rec.num_parts
    assert np.allclose(objs[0].getTranslation(), [1.0, 2.0, 3.0])


def test_hull_vertex_cap_is_a_close_inner_approximation():
    import trimesh

    from hgc.objects.decompose import cap_hull_vertices

    ball = trimesh.creation.icosphere(3, radius=0.04)
    capped = cap_hull_vertices(ball, 128)
    assert len(capped.vertices) <= 128 and capped.is_watertight
    assert capped.volume <= ball.volume and capped.volume > 0.95 * ball.volume
    outside = -trimesh.proximity.signed_distance(capped, ball.vertices)
    assert outside.max() < 0.0015  # m: no original vertex is more than 1.5 mm outside the capped part
    box = trimesh.creation.box((0.1, 0.05, 0.02))
    assert cap_hull_vertices(box, 96) is box  # small parts are kept as they are
