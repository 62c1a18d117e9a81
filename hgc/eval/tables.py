"""Results tables (markdown) from ``flows.evaluate`` JSON files, with each row's MLflow run id.

    python -m hgc.eval.tables protocols r1.json r2.json ...   # methods x protocols, each at its own friction
    python -m hgc.eval.tables friction r1.json ...            # SR / CR against friction, per method and protocol
    python -m hgc.eval.tables budget g55.json g220.json ...   # the planner: SR / CR against its SA steps
    python -m hgc.eval.tables selection r1.json ...           # candidates x ranker: SR, CR, per type, outcomes
    python -m hgc.eval.tables mass r1.json ...                # SR against the attempted objects' masses

``NAME=FILE`` names a file's rows (the method column; for ``budget``, the SA steps).

A JSON of several protocols (``--mode a,b --friction x,y``) holds one summary per
(mode, friction) in ``protocols``; every summary carries its own ``mlflow_run_id``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hgc.eval.dexgraspbench import FRICTION as DEXGRASPBENCH_FRICTION
from hgc.eval.physics import MODES

# The friction each protocol is defined at: ours and the paper's as built (hand and objects
# 1.0), DexGraspBench's 0.6 (hgc.eval.dexgraspbench.FRICTION). None = as built.
OWN_FRICTION = {"approach": (None, 1.0), "approach_staircase": (None, 1.0), "placed": (None, 1.0),
                "paper_sim": (None, 1.0), "dexgraspbench": (None, DEXGRASPBENCH_FRICTION[0])}


def summaries(paths) -> list[dict]:
    """Every (mode, friction) summary in the files, each with the ``file`` it came from."""
    out = []
    for p in paths:
        data = json.loads(Path(p).read_text())
        for s in data.get("protocols", [data]):
            out.append({**s, "file": str(p)})
    return out


def rate(s: dict, key: str) -> str:
    lo, hi = s.get(f"{key}_ci95") or (None, None)
    ci = "" if lo is None else f" [{100 * lo:.1f}, {100 * hi:.1f}]"
    return f"{100 * s[key]:.1f}%{ci}"


def run_id(s: dict) -> str:
    return f"`{s.get('mlflow_run_id', '')[:8]}`" if s.get("mlflow_run_id") else "-"


def label(s: dict) -> str:
    return s.get("label") or s["method"]


def protocols_table(rows: list[dict]) -> str:
    """One row per method, one column pair per protocol at its own friction."""
    methods = list(dict.fromkeys(label(s) for s in rows))
    head = "| method | " + " | ".join(f"{m} SR | {m} CR" for m in MODES) + " | attempts | runs |"
    lines = [head, "| --- " * (2 + 2 * len(MODES) + 1) + "|"]
    for m in methods:
        cells, ids, attempts = [], [], ""
        for mode in MODES:
            hit = [s for s in rows if label(s) == m and s.get("mode") == mode
                   and s.get("friction") in OWN_FRICTION[mode]]
            if hit:
                cells += [rate(hit[0], "success_rate"), rate(hit[0], "completion_rate")]
                ids.append(run_id(hit[0]))
                attempts = str(hit[0]["attempts"])
            else:
                cells += ["-", "-"]
        lines.append(f"| {m} | " + " | ".join(cells) + f" | {attempts} | {', '.join(ids)} |")
    return "\n".join(lines)


def friction_table(rows: list[dict]) -> str:
    """SR / CR per (method, protocol) row, one column per friction."""
    frictions = sorted({1.0 if s.get("friction") is None else s["friction"] for s in rows})
    lines = ["| method | protocol | " + " | ".join(f"μ {f:g}: SR / CR" for f in frictions) + " | runs |",
             "| --- " * (3 + len(frictions)) + "|"]
    for m in dict.fromkeys(label(s) for s in rows):
        for mode in MODES:
            mine = {1.0 if s.get("friction") is None else s["friction"]: s for s in rows
                    if label(s) == m and s.get("mode") == mode}
            if not mine:
                continue
            cells = [f"{100 * mine[f]['success_rate']:.1f} / {100 * mine[f]['completion_rate']:.1f}%"
                     if f in mine else "-" for f in frictions]
            lines.append(f"| {m} | {mode} | " + " | ".join(cells) + " | "
                         + ", ".join(run_id(mine[f]) for f in frictions if f in mine) + " |")
    return "\n".join(lines)


def budget_table(rows: list[dict]) -> str:
    """The planner's rows by SA steps: SR, CR, seconds per scene (4 views share one plan), run."""
    lines = ["| SA steps | s per scene (measured) | SR | CR | attempts | force closure at the stall | outcomes | run |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for s in sorted(rows, key=lambda s: s.get("graspit_steps", 0)):
        per_scene = s["time_per_view_s"] * s["views"] / max(s["scenes"], 1)
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(s["outcomes"].items(), key=lambda kv: -kv[1]))
        fc = "-" if s.get("force_closure_rate") is None else f"{100 * s['force_closure_rate']:.0f}%"
        lines.append(f"| {s.get('graspit_steps', '?')} | {per_scene:.0f} | {rate(s, 'success_rate')} | "
                     f"{rate(s, 'completion_rate')} | {s['attempts']} | {fc} | {outcomes} | {run_id(s)} |")
    return "\n".join(lines)


TYPE_ABBREVIATIONS = {"parallel_extension": "PE", "pen_pinch": "PP", "palmar_pinch": "PaP",
                      "precision_sphere": "PS", "medium_wrap": "MW"}


def selection_table(rows: list[dict]) -> str:
    """One row per run: its candidates and ranker (``selection.*``), SR and CR with intervals,
    attempts, SR per type (attempts), outcomes, seconds per view to propose, run."""
    lines = ["| row | candidates | ranker | SR [95%] | CR [95%] | attempts | SR per type (attempts) | outcomes | "
             "s / view | run |", "| --- " * 10 + "|"]
    for s in rows:
        ev = s.get("selection", s.get("evaluate", {}))  # a JSON written before the split: in "evaluate"
        per_type = ", ".join(f"{TYPE_ABBREVIATIONS.get(n, n)} {100 * t['success_rate']:.0f}% ({t['attempts']})"
                             for n, t in s.get("per_type", {}).items() if t.get("attempts"))
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(s["outcomes"].items(), key=lambda kv: -kv[1]))
        cand = ev.get("candidates", "hgc") + (f", top {ev['top_bins']} bins" if ev.get("top_bins", 1) > 1 else "")
        lines.append(f"| {label(s)} | {cand} | {ev.get('ranker', 'score')} | {rate(s, 'success_rate')} | "
                     f"{rate(s, 'completion_rate')} | {s['attempts']} | {per_type} | {outcomes} | "
                     f"{s['time_per_view_s']:.2f} | {run_id(s)} |")
    return "\n".join(lines)


# kg, edges of the mass bins of the mass table: a tennis ball, a can, a full bottle
MASS_BINS = (0.0, 0.1, 0.2, 0.4, 1.5)


def mass_bins(masses) -> np.ndarray:
    """(n,) int: the ``MASS_BINS`` bin of each of ``masses`` (n,) kg (beyond the edges: the end bins)."""
    edges = np.asarray(MASS_BINS)
    return np.clip(np.searchsorted(edges, np.asarray(masses, dtype=float), side="right") - 1, 0, len(edges) - 2)


def mass_bin_names() -> list[str]:
    """One name per ``MASS_BINS`` bin, "0.1-0.2" style (kg)."""
    return [f"{a:g}-{b:g}" for a, b in zip(MASS_BINS[:-1], MASS_BINS[1:], strict=True)]


def mass_table(rows: list[dict]) -> str:
    """SR [95%] per bin of the attempted objects' masses (``MASS_BINS``), one column per run.

    Reads each run's executed grasps (``grasps_file``, its ``object_id`` and ``success`` per
    attempt) and the masses of its library (``library_root``).
    """
    from hgc.eval.intervals import wilson_interval
    from hgc.objects import ObjectLibrary

    names = mass_bin_names()
    head = ["| mass (kg) |" + "".join(f" {label(s)} |" for s in rows), "| --- " * (len(rows) + 1) + "|"]
    cells: list[list[str]] = [[] for _ in names]
    for s in rows:
        grasps = np.load(s["grasps_file"], allow_pickle=False)
        lib = ObjectLibrary(s["library_root"])
        ids, ok = grasps["object_id"].astype(str), grasps["success"].astype(bool)
        mass = {oid: lib.get(oid).mass for oid in set(ids)}
        k = mass_bins([mass[i] for i in ids])
        for b in range(len(names)):
            n, hit = int(np.sum(k == b)), int(np.sum(ok[k == b]))
            lo, hi = wilson_interval(hit, n)
            objs = len({i for i, j in zip(ids, k, strict=True) if j == b})
            cells[b].append(f"{100 * hit / n:.1f}% [{100 * lo:.0f}, {100 * hi:.0f}] ({n}, {objs} obj.)" if n else "-")
    body = [f"| {name} | " + " | ".join(c) + " |" for name, c in zip(names, cells, strict=True)]
    return "\n".join(head + body)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("table", choices=["protocols", "friction", "budget", "selection", "mass"])
    p.add_argument("files", nargs="+", help="flows.evaluate JSON files; NAME=FILE labels a file's rows")
    args = p.parse_args(argv)
    rows = []
    for f in args.files:
        name, _, path = f.rpartition("=") if "=" in f else ("", "", f)
        for s in summaries([path]):
            if name:
                s["label"] = name
            rows.append(s)
    if args.table == "budget":  # our protocol as built; the steps from the label (STEPS=FILE) or the JSON's config
        rows = [s for s in rows if s.get("mode", "approach") == "approach" and s.get("friction") in (None, 1.0)]
        for s in rows:
            given = s.get("label", "")
            s["graspit_steps"] = int(given) if given.isdigit() else s.get("evaluate", {}).get("graspit_steps")
        print(budget_table(rows))
    elif args.table == "selection":
        print(selection_table(rows))
    elif args.table == "mass":
        print(mass_table([s for s in rows if s.get("grasps_file")]))
    else:
        print((protocols_table if args.table == "protocols" else friction_table)(rows))


if __name__ == "__main__":
    main()
