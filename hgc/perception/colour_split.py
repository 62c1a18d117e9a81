"""The colour image where it is given: clusters cut where touching objects differ in colour.

Geometry alone merges objects that touch into one cluster, and cuts a long one (a banana, a
drill) into pieces (``hgc.perception.segmentation.split_long``). With the camera's colour image a
cluster is instead cut in two by k-means on position and colour together, and the cut is kept
only where its two sides differ in colour by more than :data:`SPLIT_DELTA_E` (CIE76 on Lab: a
red box beside a blue one, not the shading of one surface) and each side holds together in
space; each side is tried again, so a pile of a few touching objects comes apart. A long
object of one colour stays whole.
"""

from __future__ import annotations

import numpy as np

SPLIT_DELTA_E = 25.0  # CIE76 between the two sides' mean colours; a clear difference of hue or lightness
SPLIT_MIN_EXTENT = 0.06  # m: a cluster shorter than this along its main axis is one object (a cut is left untried)
POSITION_SCALE = 0.05  # m of position that weigh as much as COLOUR_SCALE of Lab in the k-means
COLOUR_SCALE = 20.0  # Lab units
CONNECTED_SHARE = 0.8  # of a side's points: the share its largest connected piece must hold
MAX_DEPTH = 3  # cuts tried within cuts: up to 2^3 objects from one cluster


def srgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """(K, 3) CIE Lab (D65) of (K, 3) uint8 sRGB colours."""
    c = np.asarray(rgb, dtype=float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    xyz = lin @ np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]).T
    xyz /= np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[:, 1] - 16, 500 * (f[:, 0] - f[:, 1]), 200 * (f[:, 1] - f[:, 2])], axis=1)


def _holds_together(points: np.ndarray, radius: float) -> bool:
    """Whether most of ``points`` (:data:`CONNECTED_SHARE`) form one piece at ``radius``."""
    from hgc.perception.segmentation import connected_pieces

    return np.bincount(connected_pieces(points, radius)).max() >= CONNECTED_SHARE * len(points)


def colour_cut(points: np.ndarray, lab: np.ndarray, radius: float, min_cluster: int, seed: int = 0,
               depth: int = 0) -> list[np.ndarray]:
    """One cluster as the rows of the objects its colours tell apart (module docstring).

    Args: points: (K, 3) m. lab: (K, 3) their Lab colours. radius: m, the clusters' neighbourhood
        (a side must hold together at it). min_cluster: smallest side kept. seed: the k-means.
    Returns: row arrays into the K points, one per object (the whole cluster when no cut holds).
    """
    from sklearn.cluster import KMeans

    from hgc.perception.segmentation import main_extent

    rows = np.arange(len(points))
    if depth >= MAX_DEPTH or len(points) < 2 * min_cluster or main_extent(points) < SPLIT_MIN_EXTENT:
        return [rows]
    features = np.hstack([points / POSITION_SCALE, lab / COLOUR_SCALE])
    side = KMeans(n_clusters=2, n_init=3, random_state=seed).fit_predict(features)
    parts = [rows[side == s] for s in (0, 1)]
    if min(len(p) for p in parts) < min_cluster:
        return [rows]
    delta = np.linalg.norm(lab[parts[0]].mean(0) - lab[parts[1]].mean(0))
    if delta < SPLIT_DELTA_E or not all(_holds_together(points[p], radius) for p in parts):
        return [rows]
    return [p[sub] for p in parts for sub in colour_cut(points[p], lab[p], radius, min_cluster, seed, depth + 1)]


def split_by_colour(points: np.ndarray, labels: np.ndarray, rgb: np.ndarray, radius: float, min_cluster: int,
                    seed: int = 0) -> np.ndarray:
    """``labels`` with every cluster cut by :func:`colour_cut`; renumbered largest first.

    Args: points: (N, 3) m, table frame. labels: (N,) int (-1 = none). rgb: (N, 3) uint8 each
        point's colour. radius: m, DBSCAN's neighbourhood. min_cluster: points.
    Returns: (N,) int64.
    """
    from hgc.perception.segmentation import SPACING_FACTOR, median_spacing

    lab, pts = srgb_to_lab(rgb), np.asarray(points, dtype=float)
    pieces = []
    for c in np.unique(labels[labels >= 0]):
        rows = np.flatnonzero(labels == c)
        r = max(radius, SPACING_FACTOR * median_spacing(pts[rows]))  # as the clusters were found
        pieces += [rows[p] for p in colour_cut(pts[rows], lab[rows], r, min_cluster, seed)]
    out = np.full(len(labels), -1, dtype=np.int64)
    for new, i in enumerate(sorted(range(len(pieces)), key=lambda i: -len(pieces[i]))):  # largest first
        out[pieces[i]] = new
    return out
