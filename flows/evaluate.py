"""Evaluate a grasp method in MuJoCo on the stored test scenes (Prefect flow, tracked in MLflow).

    python -m flows.evaluate [--config ...] [--checkpoint PATH|models:/NAME/VERSION]
        [--method hgc|oracle|random] [--scenes N] [--seed S] [--out results.json]

Views of the test split (novel objects) in ``--data-dir`` (``python -m flows.scenes``);
``--scenes N`` uses the first N test scenes. Per view and object the best 2 grasps are
executed by the data stages' execution (``hgc.eval.protocol``). Prints a table, writes
JSON (``method``, ``success_rate``, ``completion_rate``, ``interpenetration_cm3``,
``time_per_view_s``, ``attempts``, ``objects``, ``scenes``, per type) and logs an MLflow run
(experiment ``hgc-evaluate``) with the JSON as an artifact. Without ``--checkpoint`` the
shipped model is used.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from prefect import flow, task

from flows.cli import StageArgs, make_parser, run_main
from hgc.config import Config
from hgc.eval.methods import hgc_method, oracle_method, random_method
from hgc.eval.protocol import evaluate_views, summarize
from hgc.grasps.encoding import GraspCodec
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.objects import ObjectLibrary
from hgc.tracking import DEFAULT_TRACKING_URI, Tracker, download_model

EXPERIMENT = "hgc-evaluate"
METHODS = ("hgc", "oracle", "random")


def evaluation_views(data_dir: str, scenes: int | None) -> tuple[SceneStore, list[int]]:
    store = SceneStore(data_dir, "test")
    if store.num_views == 0:
        raise FileNotFoundError(f"{data_dir}: no test-split views; make them with `python -m flows.scenes`")
    ids = store.metadata()["scene_id"].to_pylist()
    keep = sorted(set(ids))[:scenes] if scenes else sorted(set(ids))
    return store, [i for i, s in enumerate(ids) if s in set(keep)]


@task(task_run_name="evaluate-{method}")
def evaluate_task(cfg: Config, data_dir: str, method: str, checkpoint: str | None, scenes: int | None,
                  seed: int) -> dict:
    hand = load_hand(cfg.hand.name)
    store, indices = evaluation_views(data_dir, scenes)
    if method == "hgc":
        from hgc.model import GraspPredictor

        propose = hgc_method(GraspPredictor.from_checkpoint(checkpoint, device=cfg.train.device))
    elif method == "oracle":
        propose = oracle_method()
    else:
        propose = random_method(GraspCodec.from_hand(hand), seed)
    result = evaluate_views(store, indices, hand, ObjectLibrary(data_dir), propose, cfg.scenes.table_half_extent,
                            log=print)
    return summarize(method, result, hand.type_names)


@flow(name="hgc-evaluate")
def evaluate_flow(cfg: Config, data_dir: str = "data", method: str = "hgc", checkpoint: str | None = None,
                  scenes: int | None = None, seed: int = 0, tracking_uri: str = DEFAULT_TRACKING_URI) -> dict:
    out = evaluate_task(cfg, data_dir, method, checkpoint, scenes, seed)
    with Tracker.start(tracking_uri, EXPERIMENT, tags={"stage": "evaluate", "method": method}) as tracker:
        tracker.log_params({"method": method, "checkpoint": checkpoint or "shipped", "scenes": out["scenes"],
                            "views": out["views"], "seed": seed, "data.dir": data_dir})
        tracker.log_metrics({k: out[k] for k in ("success_rate", "completion_rate", "time_per_view_s")}, step=0)
        tracker.log_dict(out, "results.json")
        out["mlflow_run_id"] = tracker.run_id
    return out


def table(out: dict) -> str:
    lines = [f"method {out['method']}: SR {100 * out['success_rate']:.1f}%  CR {100 * out['completion_rate']:.1f}%  "
             f"({out['attempts']} attempts, {out['objects']} view-objects, {out['views']} views, "
             f"{out['scenes']} scenes, "
             f"{out['time_per_view_s']:.3f} s per view to propose)"]
    for name, row in out["per_type"].items():
        sr = "-" if row["success_rate"] is None else f"{100 * row['success_rate']:.1f}%"
        lines.append(f"  {name:<20} {row['attempts']:>5} attempts  SR {sr}")
    lines.append("  outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(out["outcomes"].items())))
    return "\n".join(lines)


def main(args: StageArgs) -> None:
    x = args.extra
    if x.objects_dir:
        raise NotImplementedError("--objects-dir is not supported yet; evaluate on the library's test split")
    evaluation_views(str(args.data_dir), x.scenes)  # fail before the flow when there is nothing to evaluate
    checkpoint = x.checkpoint
    if checkpoint and checkpoint.startswith(("models:/", "runs:/")):
        checkpoint = str(download_model(checkpoint, tempfile.mkdtemp(prefix="hgc-ckpt-"), args.tracking_uri))
    out = evaluate_flow(args.config, str(args.data_dir), x.method, checkpoint, x.scenes, x.seed, args.tracking_uri)
    print(table(out))
    if x.out:
        Path(x.out).write_text(json.dumps(out, indent=1) + "\n")
        print(f"results: {x.out}")


def build_parser():
    p = make_parser("flows.evaluate", "Evaluate grasps in MuJoCo on the test scenes (Prefect flow, MLflow run).")
    p.add_argument("--checkpoint", default=None, help="checkpoint path or models:/NAME/VERSION (default: shipped)")
    p.add_argument("--method", default="hgc", choices=METHODS)
    p.add_argument("--scenes", type=int, default=None, help="use the first N test scenes (default: all)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random method")
    p.add_argument("--objects-dir", default=None, help="a folder of user meshes (not supported yet)")
    p.add_argument("--out", default=None, help="write the results as JSON here")
    return p


if __name__ == "__main__":
    raise SystemExit(run_main(main, build_parser()))
