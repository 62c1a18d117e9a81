"""How good are a method's candidates on test scenes, and how close does its ranking come to a perfect one?

    python -m flows.evaluate --seed 0 --scenes 10 --set selection.per_object=16 --out wide.json
    python -m benchmarks.candidate_quality wide.json [--top 2]

Scores a grasps file, never a model: an evaluation run with a wide ``selection.per_object`` (the
best K per (view, object) pair after the cloud checks, in the method's own rank order, every one
executed) says, per pair, which of its candidates lift. From that file:

- the lift rate of all the candidates, per type and per rank;
- the method's top ``--top`` per pair (its ranks 0 and 1: what the default evaluation executes):
  SR and CR;
- a perfect ranking of the same candidates (the lifted ones first): the ceiling of SR and CR that
  any ranker of these candidates reaches; and the method's SR as a share of it;
- the (view, object) pairs with a candidate that passed the checks, of every pair of the views;
- with ``--again N``: the first N lifted candidates executed once more in their scene under the
  evaluation's protocol, each with one small pose error (5 deg or 5 mm, about the object's centre)
  and a friction drawn from 0.5-1.0 (``hgc.train.generator_trials.soft_lifts``, the soft labels'
  draw): the share that lifts again, how wide the basin of what lifted is.

The figures are ``hgc.eval.candidate_quality``'s: those of ``benchmarks/generator_candidates.py``
(which reads training scenes' executed candidates), on the evaluation's own novel-object scenes.
Ends with one JSON line.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from benchmarks import common
from hgc.config import load_config
from hgc.eval.candidate_quality import candidate_figures
from hgc.eval.intervals import wilson_interval
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.rng import make_rng
from hgc.train.generator_trials import soft_lifts
from hgc.viz.replay import read_attempt, read_results, results_world


def lift_again(out: dict, grasps: dict, count: int, seed: int, table_half_extent: float) -> tuple[int, int]:
    """(lifted again, tried) of the first ``count`` lifted rows of a grasps file, each executed once
    more with one pose error and a drawn friction (module docstring), in its own scene
    (``table_half_extent``: m, where the evaluation's JSON does not say)."""
    hand = load_hand(out.get("hand", "hit_dlr2"))
    store = SceneStore(Path(out["scene_root"]), "test")
    ids = store.view_positions
    rows = np.flatnonzero(np.asarray(grasps["success"], dtype=bool))[:count]
    rng = make_rng(seed, "candidate-quality-again")
    again, worlds = 0, {}
    for n in rows:
        view = store.view(ids[str(grasps["view_id"][n])])
        if view.scene_id not in worlds:  # a scene's views share one world (each execution starts from rest)
            worlds[view.scene_id] = results_world(out, view, hand, table_half_extent, out.get("mode", "approach"),
                                                  out.get("friction"))
        world = worlds[view.scene_id]
        a = read_attempt(grasps, int(n), view.objects)
        again += soft_lifts(world, mujoco.MjData(world.model), a.palm_pose, a.type, a.object_index, a.joints, 1, rng)
    return again, len(rows)


def main() -> None:
    p = common.parser(__doc__, config=False, data_dir=None)
    p.add_argument("results", help="an evaluation's JSON (flows.evaluate --out) run with a wide selection.per_object")
    p.add_argument("--top", type=int, default=2, help="grasps per pair the ranked and perfect rows send (paper: 2)")
    p.add_argument("--again", type=int, default=0, metavar="N",
                   help="execute the first N lifted candidates once more under a small pose error and friction 0.5-1")
    p.add_argument("--seed", type=int, default=0, help="the --again draws")
    args = p.parse_args()
    out, grasps = read_results(args.results)
    names = list(out["per_type"])
    per_object = out.get("selection", out.get("evaluate", {})).get("per_object")  # "evaluate": before the split
    if per_object is not None and per_object <= args.top:
        raise SystemExit(f"{args.results}: selection.per_object={per_object} leaves no ranking to judge; run the "
                         f"evaluation with --set selection.per_object=16 (more than --top {args.top})")
    f = candidate_figures(grasps, int(out["objects"]), args.top, names)
    pct = lambda x: f"{100 * x:.1f}%"  # noqa: E731
    print(f"{Path(args.results).name}: {f['candidates']} candidates in {f['pairs_with_candidate']} of {f['pairs']} "
          f"(view, object) pairs ({pct(f['pairs_with_candidate_share'])}); lift rate {pct(f['lift_rate'])}")
    print("  per type: " + ", ".join(f"{k} {pct(v['lift_rate'])} ({v['candidates']})" for k, v in f["per_type"].items()
                                     if v["candidates"]))
    print(f"  top {args.top} as ranked: SR {pct(f['ranked_sr'])} CR {pct(f['ranked_cr'])}; perfect ranking: SR "
          f"{pct(f['perfect_sr'])} CR {pct(f['perfect_cr'])}; ranked / perfect {f['ranked_over_perfect']:.2f}")
    figures = {"results": str(args.results), **{k: v for k, v in f.items() if k not in ("per_type", "per_rank")},
               "per_type": {k: v["lift_rate"] for k, v in f["per_type"].items()}}
    if args.again:
        again, tried = lift_again(out, grasps, args.again, args.seed, load_config(None).scenes.table_half_extent)
        figures.update(lift_again=again / max(tried, 1), lift_again_ci95=list(wilson_interval(again, tried)),
                       lift_again_tried=tried)
        print(f"  lifted candidates lifting again under one 5 mm / 5 deg error and friction 0.5-1.0: {again}/{tried} "
              f"({pct(again / max(tried, 1))})")
    common.emit(figures)


if __name__ == "__main__":
    main()
