"""Depth as a real structured-light or active-stereo camera gives it (``scenes.sensor:
structured_light``), applied to a rendered depth image before it becomes a cloud.

What real sensors do, and the figures used (facts from the literature, not fitted here):

- **Noise that grows with distance.** Axial standard deviation
  ``sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2`` m (Nguyen, Izadi and Lovell, "Modeling Kinect sensor
  noise for improved 3D reconstruction and tracking", 3DIMPVT 2012; Kinect v1, 0.5-3 m). Active
  stereo (RealSense D4xx) grows with z^2 the same way (Keselman et al., "Intel RealSense stereoscopic
  depth cameras", CVPR workshops 2017): about 1-2 mm at this project's 0.7-1 m.
- **Missing pixels at depth edges.** The projector and the camera (or the two cameras) see an
  object from two points, so the background beside its edge is seen by one only: a shadow band of
  a few pixels without depth (Mallick, Das and Majumdar, "Characterizations of noise in Kinect depth
  images: a review", IEEE Sensors Journal 2014).
- **Flying pixels.** At an edge a pixel mixes the near and the far surface and reads a depth between
  them (the same review).
- **Dark or shiny surfaces.** Too little of the pattern comes back: holes over the whole object
  (the same review; ClearGrasp's D435 frames in ``examples/captures`` show them on black cases).

The shares below are set to look like those D435 frames (about 20% of the pixels missing, mostly
at edges and on dark objects).
"""

from __future__ import annotations

import numpy as np

from hgc.perception.depth_cloud import nearest_depth_within

AXIAL = (0.0012, 0.0019, 0.4)  # (a, b, z0): sigma(z) = a + b (z - z0)^2, m (Nguyen et al. 2012)
EDGE_JUMP = 0.02  # m: a neighbour nearer by more than this makes an edge
SHADOW_PX = 3  # px: the shadow band on the far side of an edge
EDGE_DROP = 0.6  # share of the shadow band's pixels without depth
FLYING = 0.3  # share of the pixels right at an edge that read a depth between the two surfaces
DARK_OBJECTS = 0.25  # share of the objects that read as dark or shiny
DARK_DROP = 0.5  # share of a dark object's pixels without depth


def axial_sigma(z: np.ndarray) -> np.ndarray:
    """(...) m, the axial noise's standard deviation at depth ``z`` (...) m."""
    a, b, z0 = AXIAL
    return a + b * (np.asarray(z, dtype=float) - z0) ** 2


def structured_light(depth: np.ndarray, objects: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The rendered ``depth`` as a structured-light camera would give it.

    Args:
        depth: (H, W) float m, exact, 0 = no surface. Not modified.
        objects: (H, W) int, the scene object seen at each pixel, -1 = the table or nothing.
        rng: the view's random state.
    Returns: (H, W) float32 m, 0 = no reading.
    """
    z = np.array(depth, dtype=np.float64)
    valid = z > 0
    out = z.copy()
    out[valid] += rng.normal(0.0, 1.0, int(valid.sum())) * axial_sigma(z[valid])
    near1, near = nearest_depth_within(z, 1), nearest_depth_within(z, SHADOW_PX)
    at_edge = valid & (near1 < z - EDGE_JUMP)  # the far side, right at a nearer surface
    in_shadow = valid & (near < z - EDGE_JUMP)
    fly = at_edge & (rng.random(z.shape) < FLYING)
    out[fly] = near1[fly] + rng.random(int(fly.sum())) * (z[fly] - near1[fly])
    drop = in_shadow & ~fly & (rng.random(z.shape) < EDGE_DROP)
    ids = np.unique(objects[objects >= 0])
    dark = ids[rng.random(len(ids)) < DARK_OBJECTS]
    if len(dark):
        drop |= np.isin(objects, dark) & (rng.random(z.shape) < DARK_DROP)
    out[drop | ~valid] = 0.0
    return np.maximum(out, 0.0).astype(np.float32)
