"""The main job: every stage that exists so far, end to end, as one Prefect flow.

    python -m flows.pipeline [--config conf/default.yaml] [--set key=value ...] [--data-dir data]

objects -> grasps -> scenes -> train (evaluation joins when its stage lands). Each data
stage is its own sub-flow and resumes: a rerun skips every finished unit. Training
writes ``<data-dir>/models/hgc-net.pt`` and one MLflow run; a finished checkpoint for the
same config is reused (delete it, or run ``python -m flows.train``, to train again).
"""

from __future__ import annotations

from prefect import flow
from prefect.task_runners import ThreadPoolTaskRunner

from flows.cli import StageArgs, make_parser, run_main
from flows.grasps import grasps_flow
from flows.objects import objects_flow
from flows.scenes import scenes_flow, summary
from flows.train import default_out, train_flow
from flows.train import summary as train_summary
from hgc.config import Config
from hgc.hand import load_hand
from hgc.model.checkpoint import load_checkpoint
from hgc.tracking import DEFAULT_TRACKING_URI


def trained_for(cfg: Config, data_dir: str) -> bool:
    """A best checkpoint of this config's full training is already there."""
    path = default_out(data_dir)
    if not path.is_file():
        return False
    ckpt = load_checkpoint(path)
    return ckpt["config"] == cfg.to_dict() and len(ckpt.get("history", [])) >= cfg.train.epochs


@flow(name="hgc-pipeline")
def pipeline_flow(cfg: Config, data_dir: str = "data", tracking_uri: str = DEFAULT_TRACKING_URI) -> dict:
    def runner():
        return ThreadPoolTaskRunner(max_workers=cfg.run.workers)

    objects = objects_flow.with_options(task_runner=runner())(cfg.objects, cfg.run.seed, data_dir)
    grasps = grasps_flow.with_options(task_runner=runner())(cfg, data_dir, "all")
    scenes = scenes_flow.with_options(task_runner=runner())(cfg, data_dir, ("train", "test"))
    trained = {} if trained_for(cfg, data_dir) else train_flow(cfg, data_dir, None, tracking_uri)
    return {"objects": objects, "grasps": grasps, "scenes": scenes, "train": trained}


def main(args: StageArgs) -> None:
    out = pipeline_flow(args.config, str(args.data_dir), args.tracking_uri)
    print(out["objects"])
    print(out["grasps"]["table"])
    print(summary(out["scenes"], load_hand(args.config.hand.name).type_names))
    print(train_summary(out["train"]) if out["train"] else
          f"train: {default_out(args.data_dir)} already trained with this config (delete it to train again)")


if __name__ == "__main__":
    raise SystemExit(run_main(main, make_parser("flows.pipeline", "Run every stage end to end (Prefect flow).")))
