"""How good a method's candidates are and how close its ranking comes to a perfect one, from a grasps file.

An evaluation run with a wide ``selection.per_object`` executes the best K candidates of every
(view, object) pair in the method's own rank order (``hgc.eval.export`` writes them, each with its
outcome). From those rows alone, never the model (``benchmarks/candidate_quality.py`` prints them):
the candidates' lift rate; the method's top ``top`` per pair (what the default evaluation runs);
a perfect ranking of the same candidates (the lifted first), the ceiling for any ranker of them;
and the share of pairs that got a candidate through the cloud checks.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from hgc.eval.intervals import wilson_interval


def candidate_figures(grasps: dict, pairs_total: int, top: int, type_names: list[str]) -> dict:
    """The module docstring's figures.

    Args: grasps: a grasps file's arrays (``hgc.eval.export``: ``success`` (K,) bool, ``type`` (K,)
        int, ``view_id`` (K,) str, ``object_index`` (K,) int), each pair's rows in rank order.
        pairs_total: the (view, object) pairs of the evaluated views. top: grasps per pair sent.
    Returns: figures as fractions, with 95% Wilson intervals where named ``*_ci95``.
    """
    lifted = np.asarray(grasps["success"], dtype=bool)
    types = np.asarray(grasps["type"], dtype=int)
    by_pair: dict[tuple[str, int], list[int]] = defaultdict(list)
    for n, key in enumerate(zip(grasps["view_id"].tolist(), grasps["object_index"].tolist(), strict=True)):
        by_pair[key].append(n)
    ranked, perfect, done_ranked, done_perfect = [], [], 0, 0
    rank_lift: dict[int, list[bool]] = defaultdict(list)
    for rows in by_pair.values():
        mine = lifted[rows]
        for r, ok in enumerate(mine):
            rank_lift[r].append(bool(ok))
        k = min(top, len(rows))
        ranked.extend(mine[:k].tolist())
        best = np.sort(mine)[::-1][:k]  # a perfect ranker sends the lifted ones first
        perfect.extend(best.tolist())
        done_ranked += bool(mine[:k].any())
        done_perfect += bool(mine.any())
    n = len(lifted)
    sr, sr_perfect = (float(np.mean(x)) if x else 0.0 for x in (ranked, perfect))
    return {
        "candidates": n, "lift_rate": float(lifted.mean()) if n else 0.0,
        "lift_rate_ci95": list(wilson_interval(int(lifted.sum()), n)),
        "per_type": {name: {"candidates": int((types == c).sum()),
                            "lift_rate": float(lifted[types == c].mean()) if (types == c).any() else None}
                     for c, name in enumerate(type_names)},
        "per_rank": {int(r): float(np.mean(v)) for r, v in sorted(rank_lift.items())},
        "pairs": pairs_total, "pairs_with_candidate": len(by_pair),
        "pairs_with_candidate_share": len(by_pair) / max(pairs_total, 1),
        "ranked_sr": sr, "ranked_sr_ci95": list(wilson_interval(int(np.sum(ranked)), len(ranked))),
        "ranked_cr": done_ranked / max(pairs_total, 1),
        "perfect_sr": sr_perfect, "perfect_sr_ci95": list(wilson_interval(int(np.sum(perfect)), len(perfect))),
        "perfect_cr": done_perfect / max(pairs_total, 1),
        "ranked_over_perfect": sr / sr_perfect if sr_perfect else None,
        "top": top,
    }
