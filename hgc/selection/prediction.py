"""A selection's result for a user: JSON rows per grasp and per cluster, and the text ``hgc predict`` prints."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def grasp_rows(grasps, type_names: list[str], labels: np.ndarray, cloud: np.ndarray, passed: bool,
               failed: list[str] | None = None) -> list[dict]:
    """One JSON row per grasp, in the given order (``point``: the cloud point it was predicted at,
    ``cluster``: that point's cluster or object label, -1 = none)."""
    rows = []
    for k in range(len(grasps)):
        n = int(grasps.point_indices[k])
        row = {"score": float(grasps.scores[k]), "type": int(grasps.types[k]),
               "type_name": type_names[int(grasps.types[k])], "cluster": int(labels[n]), "passed": passed,
               "point": cloud[n].tolist(), "position": grasps.positions[k].tolist(),
               "quaternion_wxyz": grasps.quaternions[k].tolist(), "joints": grasps.joints[k].tolist()}
        if failed is not None:
            row["failed_check"] = failed[k]
        rows.append(row)
    return rows


def cluster_rows(labels: np.ndarray, cloud: np.ndarray, ranked: list[dict]) -> list[dict]:
    """One JSON row per cluster (object label >= 0): its points, centre (m, table frame) and the
    ranks of its grasps that passed the checks (empty: none passed)."""
    out = []
    for c in np.unique(labels[labels >= 0]):
        mine = cloud[labels == c]
        out.append({"cluster": int(c), "points": int(len(mine)), "centre": mine.mean(0).round(4).tolist(),
                    "ranks": [r["rank"] for r in ranked if r["cluster"] == c]})
    return out


def table(result: dict, top: int) -> str:
    """The best ``top`` ranked grasps, grouped by cluster (best cluster first), and what was refused."""
    rows = result["grasps"][:top]
    lines = [f"{result['candidates_total']} candidates from {result['points']} points, objects: {result['objects']}; "
             f"{result['grasps_total']} passed the checks (the best {result['per_object']} per object, ranked by "
             f"{result['ranker']}), the best {len(rows)} (table frame, m):",
             f"  {'cluster':>7} {'rank':>4} {'score':>6} {'type':<20} {'x':>7} {'y':>7} {'z':>7}"]
    for c in dict.fromkeys(r["cluster"] for r in rows):
        for r in (r for r in rows if r["cluster"] == c):
            x, y, z = r["position"]
            lines.append(f"  {c:>7} {r['rank']:>4} {r['score']:>6.3f} {r['type_name']:<20} "
                         f"{x:>7.3f} {y:>7.3f} {z:>7.3f}")
    empty = [c["cluster"] for c in result["clusters"] if not c["ranks"]]
    if empty:
        lines.append(f"  clusters without a grasp that passed: {', '.join(map(str, empty))}")
    failed = {}
    for r in result["rejected"]:
        failed[r["failed_check"]] = failed.get(r["failed_check"], 0) + 1
    if failed:
        lines.append("  refused by the checks (listed apart in grasps.json, 'rejected'): "
                     + ", ".join(f"{n} {check}" for check, n in sorted(failed.items())))
    lines.append(f"written: {Path(result['picture']).parent}/grasps.json, grasps.npz, grasps.png")
    return "\n".join(lines)
