"""Evaluator variants, each trained and then evaluated in MuJoCo on the same new scenes: the table
of issue 30 (training data x labels x refinement) and the learning curve.

    python -m benchmarks.evaluator_variants --data-dir data/large --config conf/large.yaml \\
        --variant offline="evaluator.data=offline" --variant mix="evaluator.data=mix" \\
        --variant mix-soft="evaluator.data=mix evaluator.labels=soft" \\
        --seed 11 --scenes 10 --layouts dense,structured --refine 0,16 [--out variants.json]

    # the learning curve: the same variant on nested shares of the training scenes
    python -m benchmarks.evaluator_variants ... --curve 0.125,0.25,0.5,1 --variant mix="evaluator.data=mix"

    # the same evaluators ranking another HGC-Net's candidates
    python -m benchmarks.evaluator_variants ... --checkpoint data/large/models/hgc-net.pt --tag ft+

Each variant is ``NAME="key=value key=value"`` (``--set`` overrides of the training); with
``--curve`` every variant is trained once per share (``evaluator.train_fraction``). The variant
``NAME=shipped`` is not trained: it evaluates the shipped evaluator (the "before" row). A
``--set key=value`` outside the variants goes to every command (e.g. ``run.workers=1``). A variant's
checkpoint (``<data-dir>/models/variants/<name>.pt``) and each evaluation's results
(``<data-dir>/eval/variants/<name>-<layout>-refine<k>.json``) are kept: a rerun skips what is
done. The evaluations run ``hgc evaluate --seed S --scenes N`` with the variant as
``selection.evaluator_checkpoint`` (approach mode, top 2 per object). Prints one row per
(variant, layout, refinement) with SR / CR, 95% intervals, attempts and MLflow run ids, and
per-type SR; ends with one JSON line (also written to ``--out``).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

from benchmarks import common


def run(cmd: list[str]) -> None:
    print("$ " + " ".join(shlex.quote(c) for c in cmd), flush=True)
    r = subprocess.run(cmd, stdout=sys.stdout, stderr=sys.stderr)
    if r.returncode != 0:
        raise SystemExit(f"failed ({r.returncode}): {' '.join(cmd)}")


def plot_curve(rows: list[dict], path: Path) -> None:
    """SR (with its 95% interval) against the share of the training scenes, one line per variant and layout."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    keys = sorted({(r["variant"].rsplit("-", 1)[0], r["layout"], r["refine"]) for r in rows if r["share"] is not None})
    for name, layout, k in keys:
        pts = sorted((r["share"], r["success_rate"], *(r["success_rate_ci95"] or (None, None))) for r in rows
                     if r["share"] is not None and r["layout"] == layout and r["refine"] == k
                     and r["variant"].rsplit("-", 1)[0] == name)
        x, y, lo, hi = (list(v) for v in zip(*pts, strict=True))
        line, = ax.plot(x, y, marker="o", label=f"{name}, {layout}" + (f", refine {k}" if k else ""))
        if len(x) > 1 and all(v is not None for v in lo + hi):
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.15)
        else:  # one point, or a saved table without every interval: bars where there is one
            for xi, yi, l, h in zip(x, y, lo, hi, strict=True):
                if l is not None and h is not None:
                    ax.errorbar([xi], [yi], yerr=[[yi - l], [h - yi]], color=line.get_color(), capsize=3)
    for r in rows:
        if r["share"] is None and r["variant"] == "shipped":
            ax.axhline(r["success_rate"], ls="--", lw=0.8, color="grey")
            ax.annotate(f"shipped, {r['layout']}", (1.0, r["success_rate"]), fontsize=7, color="grey",
                        ha="right", va="bottom")
    ax.set_xscale("log", base=2)
    shares = sorted({r["share"] for r in rows if r["share"] is not None})
    ax.set_xticks(shares, [f"1/{round(1 / s)}" if s < 1 else f"{s:g}" for s in shares])
    ax.set_xlabel("share of the large run's training scenes")
    ax.set_ylabel("success rate (top 2 per object)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    print(f"learning curve: {path}")


def main() -> None:
    p = common.parser(__doc__)
    p.add_argument("--tracking-uri", default=None, help="MLflow store (default: the commands' default)")
    p.add_argument("--variant", action="append", required=True, metavar='NAME="key=value ..."')
    p.add_argument("--curve", default="", help="shares of the training scenes, e.g. 0.125,0.25,0.5,1")
    p.add_argument("--seed", type=int, required=True, help="the new test scenes' seed (not 0 or 7)")
    p.add_argument("--scenes", type=int, default=10)
    p.add_argument("--layouts", default="dense,structured")
    p.add_argument("--refine", default="0", help="selection.refine_samples values, e.g. 0,16")
    p.add_argument("--checkpoint", default=None,
                   help="the HGC-Net checkpoint every evaluation proposes with (default: shipped)")
    p.add_argument("--tag", default="", help="prefix of every row's name and result file (e.g. the HGC-Net used)")
    p.add_argument("--out", default=None)
    p.add_argument("--plot", default=None, help="with --curve: the learning curve's PNG (SR against the share)")
    p.add_argument("--replot", default=None, metavar="JSON",
                   help="draw --plot from a saved --out table instead of running anything")
    if "--replot" in sys.argv:  # only the table and the picture are needed
        q = argparse.ArgumentParser()
        q.add_argument("--replot", required=True)
        q.add_argument("--plot", required=True)
        b, _ = q.parse_known_args()
        plot_curve(json.loads(Path(b.replot).read_text())["rows"], Path(b.plot))
        return
    a = p.parse_args()
    hgc = os.path.join(os.path.dirname(sys.executable), "hgc")
    shared = (["--config", a.config] if a.config else []) + ["--data-dir", a.data_dir] + \
        (["--tracking-uri", a.tracking_uri] if a.tracking_uri else []) + sum((["--set", s] for s in a.overrides), [])
    variants = []
    for spec in a.variant:
        name, _, sets = spec.partition("=")
        if not name or not sets:
            raise SystemExit(f'--variant {spec!r}: write NAME="key=value key=value"')
        if sets.strip() == "shipped":
            variants.append((name, None, None))
            continue
        for share in ([float(x) for x in a.curve.split(",")] if a.curve else [None]):
            label = name if share is None else f"{name}-{share:g}"
            extra = sets.split() + ([f"evaluator.train_fraction={share}"] if share is not None else [])
            variants.append((label, extra, share))
    rows = []
    for label, sets, share in variants:
        ckpt = Path(a.data_dir) / "models" / "variants" / f"{label}.pt"
        if sets is not None and not ckpt.is_file():
            run([hgc, "train-evaluator", *shared, "--out", str(ckpt), *sum((["--set", s] for s in sets), [])])
        chosen = ["--set", f"selection.evaluator_checkpoint={ckpt}"] if sets is not None else []
        for layout in a.layouts.split(","):
            for k in (int(x) for x in a.refine.split(",")):
                res = Path(a.data_dir) / "eval" / "variants" / f"{a.tag}{label}-{layout}-refine{k}.json"
                if not res.is_file():
                    run([hgc, "evaluate", *shared, "--seed", str(a.seed), "--scenes", str(a.scenes), "--out", str(res),
                         *(["--checkpoint", a.checkpoint] if a.checkpoint else []),
                         "--set", f"scenes.layout={layout}", *chosen,
                         "--set", f"selection.refine_samples={k}", "--set", "evaluate.pictures=0",
                         "--set", "evaluate.replays=false"])
                out = json.loads(res.read_text())
                rows.append({"variant": a.tag + label, "share": share, "layout": layout, "refine": k,
                             "success_rate": out["success_rate"], "success_rate_ci95": out["success_rate_ci95"],
                             "completion_rate": out["completion_rate"],
                             "completion_rate_ci95": out["completion_rate_ci95"], "attempts": out["attempts"],
                             "time_per_view_s": out.get("time_per_view_s"), "run_id": out.get("mlflow_run_id"),
                             "per_type": {n: (t["attempts"], t["success_rate"]) for n, t in out["per_type"].items()}})
    print(f"\n{'variant':<22}{'layout':<12}{'refine':>7}{'SR':>8}{'95% CI':>16}{'CR':>8}{'95% CI':>16}"
          f"{'attempts':>9}{'s/view':>8}  run")
    for r in rows:
        lo, hi = r["success_rate_ci95"]
        clo, chi = r["completion_rate_ci95"]
        print(f"{r['variant']:<22}{r['layout']:<12}{r['refine']:>7}{r['success_rate']:>8.1%}"
              f"{f'[{lo:.1%}, {hi:.1%}]':>16}{r['completion_rate']:>8.1%}{f'[{clo:.1%}, {chi:.1%}]':>16}"
              f"{r['attempts']:>9}{(r['time_per_view_s'] or 0):>8.2f}  {(r['run_id'] or '')[:8]}")
        print("    per type (attempts, SR): " + ", ".join(
            f"{n} {t[0]} {t[1]:.0%}" if t[1] is not None else f"{n} 0" for n, t in r["per_type"].items()))
    if a.plot and a.curve:
        plot_curve(rows, Path(a.plot))
    line = json.dumps({"seed": a.seed, "scenes": a.scenes, "rows": rows})
    if a.out:
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(line + "\n")
    print(line)


if __name__ == "__main__":
    main()
