"""The main job: every stage that exists so far, end to end, as one Prefect flow.

    python -m flows.pipeline [--config conf/default.yaml] [--set key=value ...] [--data-dir data]

objects -> grasps -> scenes (training and evaluation join when their stages land). Each
stage is its own sub-flow and resumes: a rerun skips every finished unit.
"""

from __future__ import annotations

from prefect import flow
from prefect.task_runners import ThreadPoolTaskRunner

from flows.cli import StageArgs, make_parser, run_main
from flows.grasps import grasps_flow
from flows.objects import objects_flow
from flows.scenes import scenes_flow, summary
from hgc.config import Config
from hgc.hand import load_hand


@flow(name="hgc-pipeline")
def pipeline_flow(cfg: Config, data_dir: str = "data") -> dict:
    def runner():
        return ThreadPoolTaskRunner(max_workers=cfg.run.workers)

    objects = objects_flow.with_options(task_runner=runner())(cfg.objects, cfg.run.seed, data_dir)
    grasps = grasps_flow.with_options(task_runner=runner())(cfg, data_dir, "all")
    scenes = scenes_flow.with_options(task_runner=runner())(cfg, data_dir, ("train", "test"))
    return {"objects": objects, "grasps": grasps, "scenes": scenes}


def main(args: StageArgs) -> None:
    out = pipeline_flow(args.config, str(args.data_dir))
    print(out["objects"])
    print(out["grasps"]["table"])
    print(summary(out["scenes"], load_hand(args.config.hand.name).type_names))


if __name__ == "__main__":
    raise SystemExit(run_main(main, make_parser("flows.pipeline", "Run every stage end to end (Prefect flow).")))
