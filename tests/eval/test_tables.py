"""Results tables from evaluate JSON: each protocol's row at its own friction, run ids, the budget order."""

import json

from hgc.eval import tables


def _summary(mode, friction, sr, run, steps=None):
    return {"method": "hgc", "mode": mode, "friction": friction, "success_rate": sr, "completion_rate": sr / 2,
            "success_rate_ci95": [sr - 0.05, sr + 0.05], "completion_rate_ci95": [sr / 2 - 0.05, sr / 2 + 0.05],
            "attempts": 100, "views": 4, "scenes": 1, "time_per_view_s": 10.0, "outcomes": {"lifted": 1},
            "force_closure_rate": 0.5, "mlflow_run_id": run, "evaluate": {"graspit_steps": steps}}


def test_protocols_take_each_protocols_own_friction(tmp_path):
    rows = [_summary("approach", 0.3, 0.1, "a03"), _summary("approach", None, 0.4, "a10"),
            _summary("placed", None, 0.2, "p10"), _summary("dexgraspbench", 1.0, 0.3, "d10"),
            _summary("dexgraspbench", 0.6, 0.05, "d06")]
    f = tmp_path / "r.json"
    f.write_text(json.dumps({**rows[0], "protocols": rows}))
    table = tables.protocols_table([{**s, "label": "HGC"} for s in tables.summaries([f])])
    line = table.splitlines()[2]
    assert line.startswith("| HGC | 40.0% [35.0, 45.0] |")  # approach as built, not at 0.3
    assert "5.0% [0.0, 10.0]" in line and "30.0%" not in line  # dexgraspbench at its own 0.6
    assert "`a10`, `p10`, `d06`" in line
    sweep = tables.friction_table(tables.summaries([f]))
    assert "| hgc | approach | 10.0 / 5.0% | - | 40.0 / 20.0% |" in sweep  # as built counts as 1.0; none at 0.6


def test_budget_rows_sorted_by_steps():
    rows = [{**_summary("approach", None, 0.2, "b450"), "graspit_steps": 450},
            {**_summary("approach", None, 0.1, "b55"), "graspit_steps": 55}]
    lines = tables.budget_table(rows).splitlines()[2:]
    assert lines[0].startswith("| 55 | 40 |") and lines[1].startswith("| 450 |")  # 10 s x 4 views / 1 scene


def test_selection_rows_name_source_ranker_and_types(tmp_path):
    s = _summary("approach", None, 0.5, "abcdef123")
    s["evaluate"] = {"candidates": "both", "ranker": "evaluator", "top_bins": 2}
    s["per_type"] = {"parallel_extension": {"attempts": 10, "success_rate": 0.6},
                     "pen_pinch": {"attempts": 0, "success_rate": None}}
    f = tmp_path / "r.json"
    f.write_text(json.dumps(s))
    tables.main(["selection", f"evaluator=both={f}"])
    row = tables.selection_table([{**x, "label": "ev"} for x in tables.summaries([f])]).splitlines()[2]
    assert row.startswith("| ev | both, top 2 bins | evaluator | 50.0% [45.0, 55.0] |")
    assert "PE 60% (10)" in row and "PP" not in row and "`abcdef12`" in row


def test_mass_table_bins_attempts_by_their_objects_library_mass(tmp_path):
    """SR per mass bin from a run's grasps file and its library's masses (one light and one heavy
    object: the heavy one's attempts land in its bin, with their rate)."""
    import numpy as np

    from hgc.config import ObjectsConfig
    from hgc.objects import ObjectLibrary, build_library

    cfg = ObjectsConfig(num_objects=2, families=("ball", "cylinder"), test_fraction=0.0, decomposition="hull")
    build_library(cfg, tmp_path, seed=3)
    lib = ObjectLibrary(tmp_path)
    light, heavy = sorted(lib.ids(), key=lambda i: lib.get(i).mass)
    ids = np.array([light] * 4 + [heavy] * 6)
    success = np.array([1, 0, 0, 0, 1, 1, 1, 0, 1, 1], dtype=bool)
    np.savez(tmp_path / "g.npz", object_id=ids, success=success)
    table = tables.mass_table([{"label": "run", "grasps_file": str(tmp_path / "g.npz"), "library_root": str(tmp_path)}])
    edges = np.asarray(tables.MASS_BINS)
    rows = table.splitlines()[2:]
    for oid, expect in ((light, "25.0%"), (heavy, "83.3%")):
        b = int(np.searchsorted(edges, lib.get(oid).mass, side="right") - 1)
        assert rows[b].split("|")[2].strip().startswith(expect), table
    assert sum(r.endswith("| - |") for r in rows) == len(rows) - len({
        int(np.searchsorted(edges, lib.get(o).mass, side="right") - 1) for o in (light, heavy)})
