"""Objects found in a single-view cloud alone: the table plane, then clusters of what stands on it.

A robot's depth image comes without the simulator's per-object segmentation, yet the
selection picks the best grasps *per object* and the sweep check tells the target's points
from its neighbours'. :func:`segment_objects` gives every point a cluster that stands for an
object:

1. the table plane, by RANSAC (``sklearn.linear_model.RANSACRegressor``: the height ``z`` as
   a plane over ``(x, y)``, robust to the objects' points, seeded); points within
   ``table_distance`` of it are the table (-1), points below it are noise (-1);
2. the points above it, clustered by density (``sklearn.cluster.DBSCAN``: a point with
   ``MIN_NEIGHBOURS`` neighbours within ``radius`` grows a cluster; sparse stray points,
   e.g. the mixed pixels along depth edges, belong to none); clusters under ``MIN_CLUSTER``
   points are noise too;
3. a cluster longer than ``split`` across the table (its principal extent in x, y: touching
   objects in one cluster are longer than one object) is cut by k-means in x, y into pieces
   about that long (``sklearn.cluster.KMeans``, seeded). Clusters are numbered by size,
   largest first.

Why scikit-learn: it is already installed with MLflow (no new download), its RANSAC and
DBSCAN are the standard, tested tools for exactly these two steps, and DBSCAN's density
rule drops stray points that plain Euclidean clustering (a KD-tree's connected components)
would keep as tiny clusters. Open3D has both too, but is a ~400 MB dependency for two calls.

Touching objects can fall into one cluster (a merge) and an object seen in two parts, e.g.
behind a neighbour, into two (a split): :func:`segmentation_agreement` counts both against a
known segmentation.

The cloud is in the table frame (z up, table top near z = 0, as every cloud fed to the
network, docs/architecture.md): the plane is fitted as a height over (x, y), so a table seen edge-on
(tilted by more than ~45 deg in this frame) is outside what this handles.
"""

from __future__ import annotations

import numpy as np

# Points within this height of the fitted table plane are the table: ~5 sigma of the views'
# depth noise (scenes.depth_noise: 1 mm), so the table's own points do not seed clusters; an
# object's lowest 6 mm go with the table.
TABLE_DISTANCE = 0.006  # m
# DBSCAN's neighbourhood: the views' points lie ~3 mm apart on the table (20,000 over a
# 45 x 45 cm crop), sparser on faces seen at a grazing angle. Measured on 20 test views of
# each layout (segmentation_agreement): 6 mm keeps 158 of 160 structured objects exact and
# merges 51 of 149 dense ones; 8 mm: 160 exact, 68 merged; 4 mm splits and misses objects.
CLUSTER_RADIUS = 0.006  # m
# A sparser cloud (fewer scenes.points_per_view, a farther camera) widens the neighbourhood to
# this many times the median spacing of the points above the table, so that the sparse faces
# seen at a grazing angle stay joined to their object (the views' spacing: 1.5-2.1 mm, so
# CLUSTER_RADIUS holds there; a 2,048-point cloud of one box: 5.8 mm, and 2x left 60% of the
# box unclustered).
SPACING_FACTOR = 3.0
MIN_NEIGHBOURS = 5  # DBSCAN min_samples: points within CLUSTER_RADIUS that make a point a cluster's core
# Clusters longer than this across the table are cut (step 3). Measured on 20 test views per
# layout: one object's cluster spans 7.5 cm (median; 90% under 14 cm dense, 19 cm structured),
# two touching objects' 19 cm, three 24 cm.
SPLIT_EXTENT = 0.14  # m
EXTENT_PERCENTILES = (3.0, 97.0)  # a cluster's extent: between these percentiles along its main axis (strays aside)
KMEANS_INITS = 3  # k-means restarts per cut cluster
MIN_CLUSTER = 40  # points: a smaller cluster is noise (-1), too little to grasp from
RANSAC_TRIALS = 100  # plane hypotheses (3 points each); with >= 30% table points the right one is all but certain
MIN_PLANE_POINTS = 3  # a plane needs three points

# segmentation_agreement: an object and a cluster count as overlapping when the cluster holds at
# least this share of the object's points (and MIN_SHARE_POINTS of them).
MIN_SHARE = 0.2
MIN_SHARE_POINTS = 20


def fit_table_plane(points: np.ndarray, distance: float = TABLE_DISTANCE, seed: int = 0,
                    trials: int = RANSAC_TRIALS) -> tuple[np.ndarray, np.ndarray]:
    """The table plane of a cloud as ``z = a x + b y + c`` by RANSAC, refitted on its inliers.

    Args:
        points: (N, 3) float m, table frame (z up). distance: m, the inlier band (vertical).
        seed: RANSAC's random state.
    Returns: (coefficients (3,) float [a, b, c], heights (N,) float m: each point's height
        above the plane, along z).
    Raises: ValueError (fewer than three points).
    """
    from sklearn.linear_model import LinearRegression, RANSACRegressor

    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) < MIN_PLANE_POINTS:
        raise ValueError(f"the cloud has {len(pts)} points: a table plane needs at least {MIN_PLANE_POINTS}")
    ransac = RANSACRegressor(LinearRegression(), min_samples=MIN_PLANE_POINTS, residual_threshold=distance,
                             max_trials=trials, random_state=seed)
    ransac.fit(pts[:, :2], pts[:, 2])
    est = ransac.estimator_
    coef = np.array([est.coef_[0], est.coef_[1], est.intercept_], dtype=float)
    return coef, pts[:, 2] - (pts[:, :2] @ coef[:2] + coef[2])


def median_spacing(points: np.ndarray) -> float:
    """The median distance (m) from a point to its nearest neighbour. points: (N >= 2, 3) float m."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(points).query(points, k=2)
    return float(np.median(d[:, 1]))


def main_extent(points: np.ndarray) -> float:
    """The length (m) of a cluster across the table: along the main axis of its (x, y), between
    ``EXTENT_PERCENTILES``. points: (N, 3) float m, table frame."""
    xy = np.asarray(points, dtype=float)[:, :2]
    xy = xy - xy.mean(0)
    _, _, vt = np.linalg.svd(xy, full_matrices=False)
    lo, hi = np.percentile(xy @ vt[0], EXTENT_PERCENTILES)
    return float(hi - lo)


def connected_pieces(points: np.ndarray, radius: float) -> np.ndarray:
    """(N,) int the piece of each of ``points`` (N, 3) m: points closer than ``radius`` m are joined,
    and so, step by step, whatever they reach (connected components of the radius graph)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pts = np.asarray(points, dtype=float)
    pairs = cKDTree(pts).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(pts), len(pts)))
    return connected_components(graph, directed=False)[1]


def split_long(points: np.ndarray, labels: np.ndarray, split: float, seed: int = 0) -> np.ndarray:
    """``labels`` with every cluster longer than ``split`` (:func:`main_extent`) cut by k-means in
    (x, y) into ``ceil(extent / split)`` pieces; renumbered largest first.

    Args: points: (N, 3) float m. labels: (N,) int clusters (-1 = none). split: m (0 = no cuts).
    Returns: (N,) int64.
    """
    from sklearn.cluster import KMeans

    pieces = []
    for c in np.unique(labels[labels >= 0]):  # ids may have gaps (clusters left out)
        rows = np.flatnonzero(labels == c)
        k = int(np.ceil(main_extent(points[rows]) / split)) if split > 0 else 1
        if k <= 1:
            pieces.append(rows)
            continue
        sub = KMeans(n_clusters=k, n_init=KMEANS_INITS, random_state=seed).fit_predict(points[rows, :2])
        pieces += [rows[sub == s] for s in range(k)]
    out = np.full(len(labels), -1, dtype=np.int64)
    for new, i in enumerate(sorted(range(len(pieces)), key=lambda i: -len(pieces[i]))):  # largest first
        out[pieces[i]] = new
    return out


def segment_objects(points: np.ndarray, table_distance: float = TABLE_DISTANCE, radius: float = CLUSTER_RADIUS,
                    min_cluster: int = MIN_CLUSTER, seed: int = 0, split: float = SPLIT_EXTENT) -> np.ndarray:
    """A cluster per point, standing for the object it lies on (-1 = table or noise).

    Args:
        points: (N, 3) float m, table frame. table_distance: m above the fitted table plane
            below which a point is the table (``segmentation.table_distance``). radius: m,
            DBSCAN's neighbourhood (``segmentation.cluster_radius``), at least ``SPACING_FACTOR``
            times the median nearest-neighbour spacing of the points above the table.
            min_cluster: smallest cluster kept, points. seed: the plane fit's RANSAC and the cuts.
            split: m, clusters longer than this are cut (``segmentation.cluster_split``; 0 = never).
    Returns: (N,) int64, clusters 0, 1, ... numbered largest first; -1 = table or noise.
    """
    from sklearn.cluster import DBSCAN

    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    labels = np.full(len(pts), -1, dtype=np.int64)
    if len(pts) < MIN_PLANE_POINTS:
        return labels
    _, height = fit_table_plane(pts, table_distance, seed)
    above = np.flatnonzero(height > table_distance)
    if len(above) < min_cluster:
        return labels
    radius = max(radius, SPACING_FACTOR * median_spacing(pts[above]))
    raw = DBSCAN(eps=radius, min_samples=MIN_NEIGHBOURS).fit_predict(pts[above])
    ids, counts = np.unique(raw[raw >= 0], return_counts=True)
    ids, counts = ids[counts >= min_cluster], counts[counts >= min_cluster]
    clusters = np.full(len(raw), -1, dtype=np.int64)
    for new, old in enumerate(ids[np.argsort(-counts, kind="stable")]):  # largest first
        clusters[raw == old] = new
    labels[above] = clusters
    return split_long(pts, labels, split, seed)


def overlaps(labels: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(C, O) bool: cluster c holds at least ``MIN_SHARE`` (and ``MIN_SHARE_POINTS``) of object o's points.

    Args: labels: (N,) int clusters (-1 = none). truth: (N,) int objects (-1 = table).
    """
    labels, truth = np.asarray(labels), np.asarray(truth)
    c_n, o_n = int(labels.max(initial=-1)) + 1, int(truth.max(initial=-1)) + 1
    counts = np.zeros((c_n, o_n), dtype=np.int64)
    both = (labels >= 0) & (truth >= 0)
    np.add.at(counts, (labels[both], truth[both]), 1)
    seen = np.bincount(truth[truth >= 0], minlength=o_n)
    return (counts >= MIN_SHARE_POINTS) & (counts >= MIN_SHARE * np.maximum(seen, 1)[None, :])


def segmentation_agreement(labels: np.ndarray, truth: np.ndarray) -> dict[str, int]:
    """How clusters match a known segmentation of the same cloud.

    Args: labels: (N,) int clusters (-1 = none). truth: (N,) int objects (-1 = table).
    Returns: counts: ``objects`` (with at least ``MIN_SHARE_POINTS`` points seen), ``clusters``,
        ``merged`` (objects sharing a cluster with another object), ``split`` (objects spread
        over two or more clusters), ``missed`` (objects no cluster overlaps), ``exact``
        (objects with exactly one cluster that overlaps no other object).
    """
    truth = np.asarray(truth)
    o_n = int(truth.max(initial=-1)) + 1
    visible = np.bincount(truth[truth >= 0], minlength=o_n) >= MIN_SHARE_POINTS
    hit = overlaps(labels, truth)[:, visible] if o_n else np.zeros((0, 0), bool)
    per_object = hit.sum(0)
    shared = (hit & (hit.sum(1, keepdims=True) >= 2)).any(0)
    return {"objects": int(visible.sum()), "clusters": int(np.asarray(labels).max(initial=-1)) + 1,
            "merged": int(shared.sum()), "split": int((per_object >= 2).sum()), "missed": int((per_object == 0).sum()),
            "exact": int(((per_object == 1) & ~shared).sum())}
