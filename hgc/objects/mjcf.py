"""MJCF snippets for a library object: inline meshes, a free body, explicit inertia.

``object_mjcf`` returns the ``<asset>`` children (one ``<mesh>`` per convex part, vertices
and faces inline, so no files are needed) and a ``<body>`` with a free joint, the record's
mass and inertia about its centre of mass (the body origin), and one collision ``<geom>``
per part. Paste the first into ``<asset>`` and the second into ``<worldbody>``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

from hgc.hand.mjcf import OBJECT_CONAFFINITY, OBJECT_CONTYPE
from hgc.objects.record import ObjectRecord

CONDIM = 4  # sliding + torsional friction: what grasp trials need to resist twisting
FRICTION = (1.0, 0.005, 0.0001)  # sliding, torsional, rolling (MuJoCo's defaults for the last two)
# Collision bits, defined with the hand's (contype 1, conaffinity 3): with 2/3 an object touches
# the hand, other objects, the table and a default plane (1/1); hand links also touch each
# other, except the pairs the hand's <contact><exclude> lists (hgc.hand.mjcf).
CONTYPE = OBJECT_CONTYPE
CONAFFINITY = OBJECT_CONAFFINITY
COLLISION_GROUP = 3  # geom group of collision parts (hidden in the viewer by default)
VISUAL_GROUP = 1  # geom group of the optional visual mesh


def _nums(values: np.ndarray, fmt: str = "%.9g") -> str:
    return " ".join(fmt % v for v in np.asarray(values, dtype=float).ravel())


def _mesh_asset(name: str, mesh: trimesh.Trimesh) -> str:
    faces = " ".join(str(int(i)) for i in np.asarray(mesh.faces).ravel())
    return f'<mesh name="{name}" vertex="{_nums(mesh.vertices)}" face="{faces}"/>'


def object_mjcf(record: ObjectRecord, name: str, pos: Sequence[float] = (0.0, 0.0, 0.0),
                quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0), free: bool = True,
                friction: Sequence[float] = FRICTION, condim: int = CONDIM,
                rgba: Sequence[float] = (0.8, 0.6, 0.4, 1.0), visual: bool = False,
                contype: int = CONTYPE, conaffinity: int = CONAFFINITY) -> tuple[str, str]:
    """MJCF asset and body XML for an object.

    Args:
        record: the object (meshes in metres, origin at its centre of mass).
        name: unique prefix for the body, joint, meshes and geoms of this object.
        pos: (3,) float, body position in the parent (world) frame, metres.
        quat: (4,) float, body orientation [w, x, y, z] in the parent frame.
        free: add a free joint (``<name>_free``); False gives a fixed body.
        friction: (3,) float, geom friction (sliding, torsional, rolling).
        condim: contact dimensionality of the parts.
        rgba: (4,) float colour of the parts (and of the visual mesh).
        visual: also add the visual mesh as a non-colliding geom in group 1 (for rendering).
        contype, conaffinity: collision bits of the parts.
    Returns:
        (asset_xml, body_xml) strings.
    """
    assets = [_mesh_asset(f"{name}_part{i:03d}", p) for i, p in enumerate(record.convex_parts)]
    I = np.asarray(record.inertia, dtype=float)
    full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    body = [f'<body name="{name}" pos="{_nums(pos)}" quat="{_nums(quat)}">']
    if free:
        body.append(f'  <freejoint name="{name}_free"/>')
    body.append(f'  <inertial pos="0 0 0" mass="{record.mass:.9g}" fullinertia="{_nums(full)}"/>')
    common = (f'condim="{condim}" friction="{_nums(friction)}" contype="{contype}" conaffinity="{conaffinity}" '
              f'rgba="{_nums(rgba)}"')
    for i in range(len(record.convex_parts)):
        body.append(f'  <geom name="{name}_part{i:03d}" type="mesh" mesh="{name}_part{i:03d}" {common} '
                    f'group="{COLLISION_GROUP}"/>')
    if visual:
        assets.append(_mesh_asset(f"{name}_visual", record.mesh))
        body.append(f'  <geom name="{name}_visual" type="mesh" mesh="{name}_visual" contype="0" '
                    f'conaffinity="0" group="{VISUAL_GROUP}" rgba="{_nums(rgba)}"/>')
    body.append("</body>")
    return "\n".join(assets), "\n".join(body)


def scene_xml(records: Sequence[ObjectRecord], poses: Sequence[Sequence[float]], timestep: float = 0.002) -> str:
    """A minimal world (ground plane, gravity) with objects dropped at positions (m); for checks."""
    assets, bodies = [], []
    for i, (rec, p) in enumerate(zip(records, poses, strict=True)):
        a, b = object_mjcf(rec, f"obj{i}", pos=p)
        assets.append(a)
        bodies.append(b)
    return (f'<mujoco model="objects">\n<option timestep="{timestep}" cone="elliptic" impratio="10"/>\n'
            f'<asset>\n{chr(10).join(assets)}\n</asset>\n<worldbody>\n'
            f'<geom name="ground" type="plane" size="1 1 0.1" condim="{CONDIM}"/>\n'
            f'{chr(10).join(bodies)}\n</worldbody>\n</mujoco>\n')
