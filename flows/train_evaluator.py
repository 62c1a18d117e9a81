"""Train the grasp evaluator on every in-scene execution, tracked in MLflow, as a Prefect flow.

    python -m flows.train_evaluator [--config conf/default.yaml] [--out data/models/grasp-evaluator.pt]

Samples: every execution of the train split's scenes (``scenes/train/trials-*.parquet``),
seen from each view of its scene (``hgc.train.evaluator_data``); the last
``evaluator.val_scenes`` train scenes are held out for validation and the checkpoint choice.
One MLflow run (experiment ``hgc-evaluator``) with the config as params, per-epoch metrics,
the checkpoint registered as model ``grasp-evaluator``, and at the end the metrics on the
test split's executions (novel objects): AUC, calibration (ECE, Brier, reliability table),
top-2 precision per (view, object) pair, per type.
"""

from __future__ import annotations

from pathlib import Path

from prefect import flow, task

from flows import storage
from flows.cli import StageArgs, make_parser, run_main
from flows.serve import with_served
from hgc.config import Config
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.io.scene_trials import read_scene_trials
from hgc.io.scenes import SCENES_DIR
from hgc.model.evaluator_scorer import load_evaluator
from hgc.tracking import DEFAULT_TRACKING_URI, Tracker, plot_curves
from hgc.train.evaluator_data import ExecutionSamples, build_samples, trial_columns
from hgc.train.evaluator_loop import predict_samples, sample_metrics, train_evaluator
from hgc.train.loop import split_views
from hgc.train.metrics import calibration

EXPERIMENT = "hgc-evaluator"
MODEL_NAME = "grasp-evaluator"  # registered model name of the best checkpoint
MODELS_DIR = "models"
CURVE_KEYS = ["train/loss", "val/loss", "val/auc", "val/ece", "val/top2_precision"]


def default_out(data_dir: str | Path) -> Path:
    return Path(data_dir) / MODELS_DIR / "grasp-evaluator.pt"


def split_samples(cfg: Config, data_dir: str, split: str, progress: bool = True) -> dict[str, ExecutionSamples]:
    """The samples of ``split``: {"train", "val"} for the train split, {"test"} for the test split."""
    store = SceneStore(data_dir, split)
    if store.num_views == 0:
        raise FileNotFoundError(f"{data_dir}: no {split}-split views; make them with `python -m flows.scenes`")
    trials = trial_columns(read_scene_trials(data_dir, split))
    ev, seed = cfg.evaluator, cfg.run.seed
    if split == "test":
        return {"test": build_samples(store, range(store.num_views), trials, ev.num_points, ev.min_target_points,
                                      seed + 2, progress)}
    train_idx, val_idx = split_views(store, ev.val_scenes)
    out = {"train": build_samples(store, train_idx, trials, ev.num_points, ev.min_target_points, seed, progress)}
    if val_idx:
        out["val"] = build_samples(store, val_idx, trials, ev.num_points, ev.min_target_points, seed + 1, progress)
    return out


def per_type_metrics(probs, samples: ExecutionSamples, type_names: list[str], prefix: str) -> dict[str, float]:
    out = {}
    for t, name in enumerate(type_names):
        mine = samples.type == t
        if mine.sum() >= 2:
            out.update({k.replace(prefix, f"{prefix}/{name}", 1): v
                        for k, v in sample_metrics(probs[mine], samples.select(mine), prefix).items()})
    return out


def run_training(cfg: Config, data_dir: str, out: str, tracking_uri: str) -> dict:
    hand = load_hand(cfg.hand.name)
    samples = split_samples(cfg, data_dir, "train")
    with Tracker.start(tracking_uri, EXPERIMENT, tags={"stage": "train_evaluator"}) as tracker:
        tracker.log_params(cfg.to_dict())
        tracker.log_params({"data.dir": str(data_dir), "data.train_samples": len(samples["train"]),
                            "data.val_samples": len(samples.get("val", ())),
                            "data.train_positive_rate": float(samples["train"].lifted.mean())})
        result = train_evaluator(cfg.evaluator, samples["train"], samples.get("val"), out, cfg.run.seed,
                                 log=lambda m, e: tracker.log_metrics(m, step=e), progress=True)
        model, _, _ = load_evaluator(out)
        test: dict[str, float] = {}
        reliability = {}
        try:
            ts = split_samples(cfg, data_dir, "test")["test"]
        except (FileNotFoundError, ValueError) as e:
            print(f"train_evaluator: no test metrics ({e})", flush=True)
        else:
            probs = predict_samples(model, ts)
            test = {**sample_metrics(probs, ts, "test"), **per_type_metrics(probs, ts, hand.type_names, "test"),
                    "test/samples": float(len(ts))}
            reliability = calibration(probs, ts.lifted)
            tracker.log_metrics(test, step=result.best_epoch)
            tracker.log_dict(reliability, "test_reliability.json")
        from hgc.model.evaluator_scorer import save_evaluator

        save_evaluator(out, model, cfg.evaluator, result.best_epoch, metrics={**result.best_metrics, **test},
                       mlflow_run_id=tracker.run_id)
        tracker.log_artifact(out, "checkpoints/best")
        version = tracker.register_model(f"checkpoints/best/{Path(out).name}", MODEL_NAME)
        tracker.log_figure(plot_curves(tracking_uri, tracker.run_id, CURVE_KEYS), "curves.png")
        return {"run_id": tracker.run_id, "model_version": version, "checkpoint": str(out),
                "best_epoch": result.best_epoch, "best": result.best_metrics, "test": test,
                "reliability": reliability, "seconds": result.seconds,
                "samples": {k: len(v) for k, v in samples.items()}}


@task(task_run_name="train-grasp-evaluator")
def train_evaluator_task(cfg: Config, data_dir: str, out: str, tracking_uri: str) -> dict:
    return run_training(cfg, data_dir, out, tracking_uri)


@flow(name="hgc-train-evaluator")
def train_evaluator_flow(cfg: Config, data_dir: str = "data", out: str | None = None,
                         tracking_uri: str = DEFAULT_TRACKING_URI) -> dict:
    cfg = with_served(cfg)
    location = storage.pulled(data_dir, SCENES_DIR, MODELS_DIR)
    out = out or str(default_out(location.local))
    result = train_evaluator_task(cfg, str(location.local), out, tracking_uri)
    storage.push(location, Path(out).parent)
    return result


def summary(out: dict) -> str:
    b, t = out["best"], out["test"]
    nan = float("nan")
    return "\n".join([
        f"evaluator: best epoch {out['best_epoch']} in {out['seconds'] / 60:.1f} min; samples {out['samples']}; "
        f"MLflow run {out['run_id']}, model {MODEL_NAME} version {out['model_version']}; checkpoint {out['checkpoint']}",
        f"{'':<8}{'loss':>8}{'AUC':>8}{'ECE':>8}{'top-2':>8}{'lifted':>8}",
        *(f"{name:<8}{m.get(f'{name}/loss', nan):>8.3f}{m.get(f'{name}/auc', nan):>8.3f}"
          f"{m.get(f'{name}/ece', nan):>8.3f}{m.get(f'{name}/top2_precision', nan):>8.3f}"
          f"{m.get(f'{name}/positive_rate', nan):>8.3f}" for name, m in (("val", b), ("test", t)))])


def main(args: StageArgs) -> None:
    storage.pulled(args.data_url, SCENES_DIR, MODELS_DIR)
    out = args.extra.out or str(default_out(args.data_dir))
    print(summary(train_evaluator_flow(args.config, args.data_url, out, args.tracking_uri)))


def build_parser():
    p = make_parser("flows.train_evaluator",
                    "Train the grasp evaluator on every in-scene execution, tracked in MLflow (Prefect flow).")
    p.add_argument("--out", default=None, help="checkpoint path (default: <data-dir>/models/grasp-evaluator.pt)")
    return p


if __name__ == "__main__":
    raise SystemExit(run_main(main, build_parser()))
