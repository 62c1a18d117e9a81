"""How good are a method's candidates on test scenes, and how close does its ranking come to a perfect one?

    python -m flows.evaluate --seed 0 --scenes 10 --set evaluate.per_object=16 --out wide.json
    python -m benchmarks.candidate_quality wide.json [--top 2]

Scores a grasps file, never a model: an evaluation run with a wide ``evaluate.per_object`` (the
best K per (view, object) pair after the cloud checks, in the method's own rank order, every one
executed) says, per pair, which of its candidates lift. From that file:

- the lift rate of all the candidates, per type and per rank;
- the method's top ``--top`` per pair (its ranks 0 and 1: what the default evaluation executes):
  SR and CR;
- a perfect ranking of the same candidates (the lifted ones first): the ceiling of SR and CR that
  any ranker of these candidates reaches; and the method's SR as a share of it;
- the (view, object) pairs with a candidate that passed the checks, of every pair of the views.

The figures are ``hgc.eval.candidate_quality``'s: those of ``benchmarks/generator_candidates.py``
(which reads training scenes' executed candidates), on the evaluation's own novel-object scenes.
Ends with one JSON line.
"""

from __future__ import annotations

from pathlib import Path

from benchmarks import common
from hgc.eval.candidate_quality import candidate_figures
from hgc.viz.replay import read_results


def main() -> None:
    p = common.parser(__doc__, config=False, data_dir=None)
    p.add_argument("results", help="an evaluation's JSON (flows.evaluate --out) run with a wide evaluate.per_object")
    p.add_argument("--top", type=int, default=2, help="grasps per pair the ranked and perfect rows send (paper: 2)")
    args = p.parse_args()
    out, grasps = read_results(args.results)
    names = list(out["per_type"])
    per_object = out.get("evaluate", {}).get("per_object")
    if per_object is not None and per_object <= args.top:
        raise SystemExit(f"{args.results}: evaluate.per_object={per_object} leaves no ranking to judge; run the "
                         f"evaluation with --set evaluate.per_object=16 (more than --top {args.top})")
    f = candidate_figures(grasps, int(out["objects"]), args.top, names)
    pct = lambda x: f"{100 * x:.1f}%"  # noqa: E731
    print(f"{Path(args.results).name}: {f['candidates']} candidates in {f['pairs_with_candidate']} of {f['pairs']} "
          f"(view, object) pairs ({pct(f['pairs_with_candidate_share'])}); lift rate {pct(f['lift_rate'])}")
    print("  per type: " + ", ".join(f"{k} {pct(v['lift_rate'])} ({v['candidates']})" for k, v in f["per_type"].items()
                                     if v["candidates"]))
    print(f"  top {args.top} as ranked: SR {pct(f['ranked_sr'])} CR {pct(f['ranked_cr'])}; perfect ranking: SR "
          f"{pct(f['perfect_sr'])} CR {pct(f['perfect_cr'])}; ranked / perfect {f['ranked_over_perfect']:.2f}")
    common.emit({"results": str(args.results), **{k: v for k, v in f.items() if k not in ("per_type", "per_rank")},
                 "per_type": {k: v["lift_rate"] for k, v in f["per_type"].items()}})


if __name__ == "__main__":
    main()
