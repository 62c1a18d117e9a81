"""A training stopped after an epoch and resumed from its last checkpoint ends where an
uninterrupted one does; the training CLI fails with one line naming what is missing."""

import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from hgc.config import load_config
from hgc.grasps.encoding import GraspCodec
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.model.checkpoint import load_checkpoint
from hgc.train.loop import last_path_for, train
from tests.synthetic_views import write_synthetic_store

SMALL = ["train.batch_size=2", "train.num_points=256", "train.val_scenes=1", "train.threads=1", "train.device=cpu",
         "model.width=0.25", "model.head_width=16", "train.lr_decay_every=1"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    root = tmp_path_factory.mktemp("resume-store")
    write_synthetic_store(root, GraspCodec.from_hand(load_hand()), scenes=3, views_per_scene=2, n=384)
    return SceneStore(root, "train")


def test_resumed_training_equals_uninterrupted(store, tmp_path):
    hand = load_hand()
    codec = GraspCodec.from_hand(hand)
    whole = train(load_config(None, [*SMALL, "train.epochs=2"]), store, tmp_path / "a.pt", hand.type_names, codec,
                  progress=False)
    train(load_config(None, [*SMALL, "train.epochs=1"]), store, tmp_path / "b.pt", hand.type_names, codec,
          progress=False)
    resumed = train(load_config(None, [*SMALL, "train.epochs=2"]), store, tmp_path / "b.pt", hand.type_names, codec,
                    resume=last_path_for(tmp_path / "b.pt"), progress=False)
    assert len(resumed.history) == 2
    for a, b in zip(whole.history, resumed.history, strict=True):
        assert np.isclose(a["train/total"], b["train/total"], rtol=1e-6) and a["lr"] == b["lr"]
    wa = load_checkpoint(last_path_for(tmp_path / "a.pt"))["model"]
    wb = load_checkpoint(last_path_for(tmp_path / "b.pt"))["model"]
    assert all(torch.allclose(wa[k].float(), wb[k].float(), atol=1e-6) for k in wa)


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_fine_tuning_starts_from_the_given_weights(store, tmp_path):
    """train.init_from: the first epoch of a fine-tuning begins where the source ended (its train
    loss is below a fresh start's), and a checkpoint of another network width is refused naming
    the setting."""
    hand = load_hand()
    codec = GraspCodec.from_hand(hand)
    source = train(load_config(None, [*SMALL, "train.epochs=3"]), store, tmp_path / "src.pt", hand.type_names, codec,
                   progress=False)
    fresh = train(load_config(None, [*SMALL, "train.epochs=1"]), store, tmp_path / "fresh.pt", hand.type_names,
                  codec, progress=False)
    init = f"train.init_from={last_path_for(tmp_path / 'src.pt')}"
    tuned = train(load_config(None, [*SMALL, "train.epochs=1", init]), store, tmp_path / "tuned.pt", hand.type_names,
                  codec, progress=False)
    assert tuned.history[0]["train/total"] < fresh.history[0]["train/total"]
    assert tuned.history[0]["train/total"] < source.history[0]["train/total"]
    wide = [s if not s.startswith("model.width") else "model.width=0.5" for s in SMALL]
    with pytest.raises(ValueError, match="train.init_from"):
        train(load_config(None, [*wide, "train.epochs=1", init]), store, tmp_path / "wide.pt", hand.type_names, codec,
              progress=False)


def test_train_cli_without_scenes_fails_in_one_line(tmp_path, repo_root):
    r = subprocess.run([sys.executable, "-m", "flows.train", "--data-dir", str(tmp_path), "--tracking-uri",
                        f"sqlite:///{tmp_path}/mlflow.db"], cwd=repo_root, env=dict(os.environ),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1
    last = r.stderr.strip().splitlines()[-1]
    assert "flows.scenes" in last and "Traceback" not in r.stderr


def test_robustness_target_without_robustness_labels_names_the_settings(store, tmp_path):
    """Views labelled without robustness trials have no robustness to learn: training with
    ``train.graspable_target=robustness`` stops before the first step and says what to set."""
    hand = load_hand()
    with pytest.raises(ValueError, match=r"scenes\.robustness_trials.*train\.graspable_target=binary"):
        train(load_config(None, [*SMALL, "train.epochs=1", "train.graspable_target=robustness"]), store,
              tmp_path / "c.pt", hand.type_names, GraspCodec.from_hand(hand), progress=False)
