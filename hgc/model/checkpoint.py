"""Checkpoints: one file with the weights, the config, the hand constants and the history.

Written atomically (temporary file, then rename), so a killed training never leaves a
half checkpoint; loaded with ``torch.load(weights_only=True)`` (no pickled code runs).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

from hgc.config import ModelConfig, config_from_dict
from hgc.grasps.encoding import GraspCodec
from hgc.io.atomic import atomic_path
from hgc.model.hgc_net import HGCNet

INFERENCE_KEYS = ("format", "model", "codec", "config", "epoch", "metrics", "mlflow_run_id")  # kept by export
FORMAT = "hgc-net-1"  # bumped when the checkpoint layout changes
SHIPPED_CHECKPOINT = Path(__file__).resolve().parent / "shipped" / "hgc-net.pt"  # the repo's own model


def _save_atomic(payload: dict, path: Path) -> Path:
    """torch.save, whole or not at all (``hgc.io.atomic``)."""
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return path


def save_checkpoint(path: str | Path, model: torch.nn.Module, codec: GraspCodec, config: dict, epoch: int,
                    **extra: Any) -> Path:
    """Write ``path`` atomically. ``extra``: optimizer / scheduler states, metrics, run id, ..."""
    module = model.module if hasattr(model, "module") else model  # DistributedDataParallel
    payload = {"format": FORMAT, "model": module.state_dict(), "codec": codec.to_dict(), "config": config,
               "epoch": epoch, **extra}
    return _save_atomic(payload, Path(path))


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu", fmt: str = FORMAT,
                    shipped: Path = SHIPPED_CHECKPOINT, trainer: str = "flows.train") -> dict:
    """Read a checkpoint of format ``fmt`` (HGC-Net's by default); errors name the file and what to do.

    Args: shipped: the repo's own checkpoint of that format; trainer: the flow module that writes one.

    Raises:
        FileNotFoundError: no file at ``path`` (or a folder there).
        PermissionError: the file cannot be opened for reading.
        ValueError: a truncated, corrupt or foreign file.
    """
    path = Path(path)
    if path == shipped:
        hint = f"no model is shipped in this checkout; train one with `python -m {trainer}` and pass its path"
    else:
        hint = (f"train one with `python -m {trainer}` (written under <data-dir>/models/, or --out), "
                "or omit the path for the shipped model")
    if path.is_dir():
        raise FileNotFoundError(f"{path}: is a folder, not a checkpoint file; {hint}")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: checkpoint not found; {hint}")
    if not os.access(path, os.R_OK):
        raise PermissionError(f"{path}: checkpoint is not readable by this user; check its permissions")
    try:
        ckpt = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unreadable file is reported the same way
        # torch's own message advises weights_only=False: never right for a file that cannot be read
        raise ValueError(f"{path}: not a readable checkpoint (truncated, corrupt or not a checkpoint: "
                         f"{type(e).__name__}); give one written by `python -m {trainer}` (the --checkpoint "
                         "option), or copy it again") from e
    if not isinstance(ckpt, dict) or ckpt.get("format") != fmt:
        raise ValueError(f"{path}: not a checkpoint of format {fmt!r} "
                         f"(found {ckpt.get('format') if isinstance(ckpt, dict) else type(ckpt).__name__!r})")
    return ckpt


def model_from_checkpoint(ckpt: dict) -> tuple[HGCNet, GraspCodec, ModelConfig]:
    """The network with its weights, the codec and the model config of a loaded checkpoint."""
    model_cfg = config_from_dict(ckpt["config"]).model
    model = HGCNet.from_config(model_cfg)
    model.load_state_dict(ckpt["model"])
    return model.eval(), GraspCodec.from_dict(ckpt["codec"]), model_cfg


def export_checkpoint(src: str | Path, dst: str | Path = SHIPPED_CHECKPOINT, **provenance: Any) -> Path:
    """Write a checkpoint without its training state (optimizer, history) and, beside it,
    ``<dst>.json`` with its provenance: config, epoch, validation metrics, MLflow run id and
    whatever ``provenance`` adds (e.g. data size). The repo's shipped model is made this way:

        python -c "from hgc.model.checkpoint import export_checkpoint; export_checkpoint('data/models/hgc-net.pt')"
    """
    ckpt = load_checkpoint(src)
    dst = _save_atomic({k: ckpt[k] for k in INFERENCE_KEYS if k in ckpt}, Path(dst))
    from hgc.model.provenance import write_provenance

    write_provenance(dst, src, ckpt, config=ckpt["config"], **provenance)
    return dst
