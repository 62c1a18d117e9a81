"""The objects of a cloud on a table: given by a segmentation image or found as clusters, and the
clusters that are not objects on the table left out and listed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

MAX_BASE = 0.05  # m: a cluster whose lowest point is higher than this does not stand on the table
MAX_EXTENT = 0.45  # m across the table: longer than the network's whole crop (scenes.crop_extent) is no object
TABLE_BAND = 0.006  # m of z = 0: the table top's points (the segmentation's table_distance)
TABLE_CELL = 0.02  # m, the grid the table top's extent is drawn on
CLOSE_CELLS = 3  # cells of gap closed in it (an object's shadow, the holes of a dark surface's depth)
MIN_TABLE_POINTS = 200  # fewer table points: no table top to be beside
ON_TABLE_SHARE = 0.5  # of a cluster's points over the table top, at least: else it stands beside the table
STRUCTURE_GAP = 0.015  # m: context points this close belong to one structure
FOOT_GAP = 0.01  # m: a cluster's points this close to a tall structure beyond the workspace touch it
FOOT_SHARE = 0.1  # of its points: a wall's foot touches the wall along its length (an apple beside it: none)
RESTING_BAND = 0.01  # m above a cluster's lowest point: the points it rests on another with
RESTING_GAP = 0.02  # m: the top of what is under those points lies at most this far below them (a stereo gap)
RESTING_LEVEL = 0.005  # m ... and not higher than this above them (beside a taller side is not on it)
RESTING_REACH = 0.015  # m across (x, y) around each of those points: what is under it
RESTING_SHARE = 0.3  # of those points: the share that must be that close


def cloud_labels(seg, cloud: np.ndarray, pixels: np.ndarray, shape: tuple[int, int],
                 segmentation: str | Path | None, seed: int, max_height: float,
                 color: np.ndarray | None = None,
                 context: np.ndarray | None = None) -> tuple[np.ndarray, str, list[dict]]:
    """((N,) int64 object label per cloud point, -1 = none; where the labels came from; the
    clusters that are not objects on the table, :func:`leave_out_non_objects`'s rows): the given
    segmentation image's ids (minus 1: its 0 = no object), or clusters found from the cloud (the
    evaluation's segmenter; the non-objects left out whole before any cut). Then, with the
    colour image, clusters are cut where touching objects differ in colour
    (``hgc.perception.colour_split``: a long object of one colour stays whole); without it,
    clusters longer than ``seg.cluster_split`` are cut by geometry (``split_long``).

    Args: seg: the segmentation settings (``table_distance``, ``cluster_radius``, ``cluster_split``).
        cloud: (N, 3) m, table frame. pixels: (N,) int64 each point's flat pixel index in the
        (H, W) = ``shape`` image. color: (H, W, 3) uint8 registered to the depth, or None.
        context: (M, 3) m what the camera saw outside the workspace (``CameraCloud.context``).
    """
    if segmentation:
        from hgc.io.camera_input import read_segmentation

        given = read_segmentation(segmentation, shape).ravel()[pixels] - 1
        kept, left_out = leave_out_non_objects(cloud, given, max_height, beside=False)
        return kept, f"given: {segmentation}", left_out
    from hgc.perception.segmentation import MIN_CLUSTER, segment_objects, split_long

    whole = segment_objects(cloud, seg.table_distance, seg.cluster_radius, seed=seed, split=0.0)
    kept, left_out = leave_out_non_objects(cloud, whole, max_height)
    if color is not None:
        from hgc.perception.colour_split import split_by_colour

        pieces = split_by_colour(cloud, kept, np.asarray(color).reshape(-1, 3)[pixels], seg.cluster_radius,
                                 MIN_CLUSTER, seed)
        how = "cut where the colour image tells touching objects apart"
    else:
        pieces, how = split_long(cloud, kept, seg.cluster_split, seed), "long ones cut"
    # the pieces again: a wall's foot cut from an object, and what touches a structure beyond the workspace
    pieces, more = leave_out_non_objects(cloud, pieces, max_height, context=context)
    first = int(pieces.max(initial=-1)) + 1  # the left-out ones numbered after the objects: one id, one cluster
    rows = [{**row, "cluster": first + k} for k, row in enumerate(left_out + more)]
    return (pieces, f"clusters (hgc.perception: table plane by RANSAC, DBSCAN above it, non-objects left out, {how})",
            rows)


def leave_out_non_objects(cloud: np.ndarray, labels: np.ndarray, max_height: float,
                          max_base: float = MAX_BASE, max_extent: float = MAX_EXTENT,
                          context: np.ndarray | None = None, beside: bool = True) -> tuple[np.ndarray, list[dict]]:
    """(labels with every cluster that is not an object on the table set to -1, one row per such
    cluster: ``cluster``, ``points``, ``top_m``, ``base_m``, ``centre``, ``why`` and ``mask`` ((N,)
    bool, its points)). Not an object: its highest point lies above ``max_height`` (a robot's base,
    a wall), it stands beside the table top rather than over it (:func:`_table_region`: a robot's
    arm reaching in over the table's edge, a shelf beyond it), it is longer across the table than ``max_extent`` (a
    robot's mount plate, a shelf; ``main_extent``), it is the foot of a structure beyond the workspace taller than
    ``max_height`` (:func:`_tall_beyond`: a wall or a robot the workspace cuts, seen in
    ``context``), or it floats: its lowest point lies above ``max_base`` and not on an object that
    stands (a piece of a wall or a shelf; an object resting on another one is kept, however high
    the stack: :func:`_rests_on`).

    Args: cloud: (N, 3) float m, table frame. labels: (N,) int, -1 = none. max_height, max_base:
        m above z = 0. context: (M, 3) m, what the camera saw outside the workspace, above the
        table (``CameraCloud.context``); None: not looked at. beside: False: a cluster beside the
        table top is kept (a given segmentation's objects: its ids may cover table pixels).
    """
    from scipy.spatial import cKDTree

    from hgc.perception.segmentation import main_extent

    labels = np.asarray(labels).copy()
    clusters = [int(c) for c in np.unique(labels[labels >= 0])]
    mask = {c: labels == c for c in clusters}
    top = {c: float(cloud[mask[c], 2].max()) for c in clusters}
    base = {c: float(cloud[mask[c], 2].min()) for c in clusters}
    extent = {c: main_extent(cloud[mask[c]]) for c in clusters}
    on_table = _table_region(cloud, labels) if beside else None
    off_table = {c for c in clusters if on_table is not None and np.mean(on_table(cloud[mask[c]])) < ON_TABLE_SHARE}
    beyond = _tall_beyond(context, max_height) if context is not None and len(context) else None
    foot = {c for c in clusters if beyond is not None and np.mean(
        beyond.query(cloud[mask[c]], distance_upper_bound=FOOT_GAP)[0] < FOOT_GAP) >= FOOT_SHARE}
    fits = {c for c in clusters
            if top[c] <= max_height and extent[c] <= max_extent and c not in foot and c not in off_table}
    standing = {c for c in fits if base[c] <= max_base}
    floating = [c for c in sorted(fits) if base[c] > max_base]
    while floating:  # stacks: an object on one that stands stands too
        under = cloud[np.isin(labels, sorted(standing))]
        below = (cKDTree(under[:, :2]), under[:, 2]) if standing else None
        resting = [c for c in floating if below is not None and _rests_on(cloud[mask[c]], base[c], below)]
        if not resting:
            break
        standing |= set(resting)
        floating = [c for c in floating if c not in resting]
    out = []
    for c in clusters:
        if c in standing:
            continue
        why = (f"taller than {100 * max_height:.0f} cm" if top[c] > max_height else
               f"longer than {100 * max_extent:.0f} cm across the table" if extent[c] > max_extent else
               "beside the table top, not on it" if c in off_table else
               f"the foot of a structure taller than {100 * max_height:.0f} cm beyond the workspace" if c in foot else
               f"not on the table or an object (lowest point {100 * base[c]:.0f} cm up)")
        out.append({"cluster": c, "points": int(mask[c].sum()), "top_m": round(top[c], 4),
                    "base_m": round(base[c], 4), "centre": cloud[mask[c]].mean(0).round(4).tolist(), "why": why,
                    "mask": mask[c]})
        labels[mask[c]] = -1
    return labels, out


def _table_region(cloud: np.ndarray, labels: np.ndarray):
    """``points (K, 3) -> (K,) bool``: over the table top the cloud shows: the convex hull (a table
    top is convex) of the largest connected patch of its points in no cluster within
    :data:`TABLE_BAND` of z = 0, on a :data:`TABLE_CELL` grid with gaps of :data:`CLOSE_CELLS`
    closed, so the table under an object, at the workspace's edge too, counts; None when the cloud
    shows no table."""
    from scipy import ndimage
    from scipy.spatial import Delaunay, QhullError

    table = cloud[(np.asarray(labels) < 0) & (np.abs(cloud[:, 2]) <= TABLE_BAND), :2]
    if len(table) < MIN_TABLE_POINTS:
        return None
    lo = table.min(0) - CLOSE_CELLS * TABLE_CELL
    cells = np.ceil((table.max(0) - lo) / TABLE_CELL).astype(int) + 2 * CLOSE_CELLS + 1
    grid = np.zeros(cells, dtype=bool)
    ij = np.floor((table - lo) / TABLE_CELL).astype(int)
    grid[ij[:, 0], ij[:, 1]] = True
    patches, n = ndimage.label(ndimage.binary_closing(grid, iterations=CLOSE_CELLS), np.ones((3, 3)))
    if n == 0:
        return None
    largest = np.argwhere(patches == 1 + np.argmax(np.bincount(patches.ravel())[1:]))
    corners = (largest[:, None, :] + np.array([[0, 0], [0, 1], [1, 0], [1, 1]])).reshape(-1, 2) * TABLE_CELL + lo
    try:
        hull = Delaunay(np.unique(corners, axis=0))
    except QhullError:
        return None
    return lambda points: hull.find_simplex(np.asarray(points)[:, :2]) >= 0


def _tall_beyond(context: np.ndarray, max_height: float):
    """A KD-tree of the context points that belong to structures rising above ``max_height``
    (connected at :data:`STRUCTURE_GAP`), or None when there are none."""
    from scipy.spatial import cKDTree

    from hgc.perception.segmentation import connected_pieces

    pts = np.asarray(context, dtype=float)
    piece = connected_pieces(pts, STRUCTURE_GAP)
    top = np.full(piece.max() + 1, -np.inf)
    np.maximum.at(top, piece, pts[:, 2])
    tall = pts[top[piece] > max_height]
    return cKDTree(tall) if len(tall) else None


def _rests_on(points: np.ndarray, base: float, below) -> bool:
    """Whether a cluster's lowest points (within :data:`RESTING_BAND` of its ``base``) stand on the
    points of ``below`` (a KD-tree over their (x, y), its ``z`` beside it) for the most part
    (:data:`RESTING_SHARE`): under each, within :data:`RESTING_REACH` across, the highest point of
    ``below`` lies at most :data:`RESTING_GAP` under it and not above it (a robot's arm beside a
    pile, level with its objects' sides, rests on nothing)."""
    tree, z = below
    low = points[points[:, 2] <= base + RESTING_BAND]
    near = tree.query_ball_point(low[:, :2], RESTING_REACH)
    top = np.array([z[n].max() if n else -np.inf for n in near])
    on = (top >= low[:, 2] - RESTING_GAP) & (top <= low[:, 2] + RESTING_LEVEL)
    return bool(np.mean(on) >= RESTING_SHARE)
