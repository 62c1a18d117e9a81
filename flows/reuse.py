"""What of an earlier main job can be reused: a finished training of the same settings, an
evaluator trained with the same ``evaluator`` settings, an evaluation of the same checkpoints."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from flows.train import default_out
from hgc.config import Config, config_from_dict, move_old_keys
from hgc.model.checkpoint import load_checkpoint
from hgc.train.loop import last_path_for

# Settings that change where or how fast a stage runs, never what it makes: a checkpoint or
# an evaluation made with other values of these is still reused.
RUN_ONLY_SETTINGS = ("workers", "runner", "dask_address")
# A checkpoint whose config has no model.inplane_reference was trained before it was a setting,
# with the in-plane angle measured from d a / d el (hgc.grasps.encoding).
LEGACY_INPLANE_REFERENCE = "elevation"
EVAL_DIR = "eval"  # under the data directory: the main job's evaluation


def results_path(data_dir: str | Path) -> Path:
    """Where the main job keeps its evaluation of the trained model."""
    return Path(data_dir) / EVAL_DIR / "hgc-net.json"


def made_by(cfg: Config) -> dict:
    """The settings that decide a stage's output: the config without the run-only ones."""
    tree = cfg.to_dict()
    tree["run"] = {k: v for k, v in tree["run"].items() if k not in RUN_ONLY_SETTINGS}
    return tree


def _same_training(stored: dict, cfg: Config) -> bool:
    """A checkpoint's config (filled with today's defaults) trains what ``cfg`` trains."""
    stored = {**stored, "model": {"inplane_reference": LEGACY_INPLANE_REFERENCE, **stored.get("model", {})}}
    mine, theirs = made_by(cfg), made_by(config_from_dict(stored))
    for section in ("evaluate", "selection", "segmentation"):  # what the evaluation does, not the training
        mine.pop(section), theirs.pop(section)
    return mine == theirs


def training_state(cfg: Config, data_dir: str) -> tuple[bool, str | None]:
    """(finished, resume-from): a finished training of this config, or a killed one to continue."""
    best = default_out(data_dir)
    if best.is_file():
        ckpt = load_checkpoint(best)
        if _same_training(ckpt["config"], cfg) and len(ckpt.get("history", [])) >= cfg.train.epochs:
            return True, None
    last = last_path_for(best)
    if last.is_file() and _same_training(load_checkpoint(last)["config"], cfg):
        return False, str(last)
    return False, None


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def stored_evaluation(cfg: Config, data_dir: str, checkpoint: Path) -> dict | None:
    """The main job's earlier evaluation of this very checkpoint with these settings, if any."""
    path = results_path(data_dir)
    if not path.is_file():
        return None
    out = json.loads(path.read_text())
    made = out.get("made_by", {})
    stored = move_old_keys(made.get("config") or {})  # written before a key moved: where it is now
    same = (made.get("checkpoint_sha256") == file_digest(checkpoint) and stored == made_by(cfg)
            and made.get("evaluator_sha256") == evaluator_digest(cfg))
    return out if same else None


def evaluator_digest(cfg: Config) -> str | None:
    """The digest of the evaluator an evaluation ranks by (None: it ranks by HGC-Net's score)."""
    if cfg.selection.ranker != "evaluator":
        return None
    from hgc.model.evaluator_scorer import SHIPPED_EVALUATOR

    return file_digest(Path(cfg.selection.evaluator_checkpoint or SHIPPED_EVALUATOR))


def evaluator_finished(cfg: Config, path: Path) -> bool:
    """``path`` holds an evaluator trained with these ``evaluator`` settings, every round done."""
    if not path.is_file():
        return False
    from hgc.model.evaluator_scorer import load_evaluator

    try:
        _, ev_cfg, ckpt = load_evaluator(path)
    except (ValueError, OSError):
        return False
    return ev_cfg == cfg.evaluator and len(ckpt.get("rounds", [])) == cfg.evaluator.rounds + 1
