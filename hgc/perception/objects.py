"""The objects of a cloud on a table: given by a segmentation image or found as clusters, and the
clusters that are not objects on the table left out and listed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

MAX_BASE = 0.05  # m: a cluster whose lowest point is higher than this does not stand on the table


def cloud_labels(seg, cloud: np.ndarray, pixels: np.ndarray, shape: tuple[int, int],
                 segmentation: str | Path | None, seed: int, max_height: float) -> tuple[np.ndarray, str, list[dict]]:
    """((N,) int64 object label per cloud point, -1 = none; where the labels came from; the
    clusters that are not objects on the table, :func:`leave_out_non_objects`'s rows): the given
    segmentation image's ids (minus 1: its 0 = no object), or clusters found from the cloud (the
    evaluation's segmenter; the tall ones left out before long clusters are cut, so a wall is
    left out whole).

    Args: seg: the segmentation settings (``table_distance``, ``cluster_radius``, ``cluster_split``).
    """
    if segmentation:
        from hgc.io.camera_input import read_segmentation

        given = read_segmentation(segmentation, shape).ravel()[pixels] - 1
        kept, left_out = leave_out_non_objects(cloud, given, max_height)
        return kept, f"given: {segmentation}", left_out
    from hgc.perception.segmentation import segment_objects, split_long

    whole = segment_objects(cloud, seg.table_distance, seg.cluster_radius, seed=seed, split=0.0)
    kept, left_out = leave_out_non_objects(cloud, whole, max_height)
    return (split_long(cloud, kept, seg.cluster_split, seed), "clusters (hgc.perception.segmentation: table plane by "
            "RANSAC, DBSCAN above it, non-objects left out, long ones cut)", left_out)


def leave_out_non_objects(cloud: np.ndarray, labels: np.ndarray, max_height: float,
                 max_base: float = MAX_BASE) -> tuple[np.ndarray, list[dict]]:
    """(labels with every cluster that is not an object on the table set to -1, one row per such
    cluster: ``cluster``, ``points``, ``top_m``, ``base_m``, ``centre``, ``why`` and ``mask`` ((N,)
    bool, its points)). Not an object: its highest point lies above ``max_height`` (a robot's base,
    a wall), or its lowest above ``max_base`` (a piece of a wall or a shelf, floating over the
    table: an object stands on the table or on one that does).

    Args: cloud: (N, 3) float m, table frame. labels: (N,) int, -1 = none. max_height, max_base:
        m above z = 0.
    """
    labels = np.asarray(labels).copy()
    out = []
    for c in np.unique(labels[labels >= 0]):
        mine = labels == c
        top, base = float(cloud[mine, 2].max()), float(cloud[mine, 2].min())
        why = (f"taller than {100 * max_height:.0f} cm" if top > max_height else
               f"not on the table (lowest point {100 * base:.0f} cm up)" if base > max_base else None)
        if why:
            out.append({"cluster": int(c), "points": int(mine.sum()), "top_m": round(top, 4), "base_m": round(base, 4),
                        "centre": cloud[mine].mean(0).round(4).tolist(), "why": why, "mask": mine})
            labels[mine] = -1
    return labels, out
