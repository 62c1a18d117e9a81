"""Success-rate tables over stored grasp trials."""

from __future__ import annotations

import numpy as np

from hgc.io.grasps import read_object_grasps, read_object_stats


def success_table(root, object_ids: list[str], type_names: list[str]) -> list[dict]:
    """One row per object: trials, FCL-dropped candidates, and success rate per type.

    Rates are fractions of simulated trials of that type (None where none was simulated).
    """
    rows = []
    for oid in object_ids:
        t = read_object_grasps(root, oid)
        types = np.asarray(t["type"].to_numpy())
        ok = np.asarray(t["success"].to_numpy(zero_copy_only=False))
        stats = read_object_stats(root, oid)
        row = {"object_id": oid, "trials": len(ok), "colliding": stats.get("colliding", 0),
               "success": float(ok.mean()) if len(ok) else 0.0}
        for k, name in enumerate(type_names):
            sel = types == k
            row[name] = float(ok[sel].mean()) if sel.any() else None
        rows.append(row)
    return rows


def format_table(rows: list[dict], columns: list[str]) -> str:
    """A fixed-width text table (rates as percentages)."""
    def cell(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{100 * v:.1f}"
        return str(v)

    body = [[cell(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(c), *(len(b[i]) for b in body)) if body else len(c) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(b, widths, strict=True)) for b in body]
    return "\n".join(lines)


def markdown_table(rows: list[dict], columns: list[str]) -> str:
    """The same table as Markdown (for a Prefect artifact or docs)."""
    def cell(v):
        return "-" if v is None else (f"{100 * v:.1f}%" if isinstance(v, float) else str(v))

    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    out += ["| " + " | ".join(cell(r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join(out)
