"""Data-parallel training (two gloo processes under torchrun) follows the one-process loss curve."""

import os
import subprocess
import sys

import numpy as np
import pytest

from hgc.config import load_config
from hgc.grasps.encoding import GraspCodec
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.model.checkpoint import load_checkpoint
from hgc.train.loop import last_path_for, train
from tests.synthetic_views import write_synthetic_store

OVERRIDES = ["train.epochs=2", "train.batch_size=2", "train.num_points=256", "train.val_scenes=1",
             "train.threads=1", "train.device=cpu", "model.width=0.25", "model.head_width=16"]


@pytest.fixture(scope="module")
def store_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("ddp-store")
    hand = load_hand()
    write_synthetic_store(root, GraspCodec.from_hand(hand), scenes=3, views_per_scene=2, n=512)
    return root


def test_two_processes_match_one(store_root, tmp_path, repo_root):
    hand = load_hand()
    one = train(load_config(None, OVERRIDES), SceneStore(store_root, "train"), tmp_path / "one.pt", hand.type_names,
                GraspCodec.from_hand(hand), progress=False)
    script = repo_root / "tests" / "train" / "ddp_train_script.py"
    env = dict(os.environ, PYTHONPATH=str(repo_root), OMP_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2",
                        str(script), str(store_root), str(tmp_path / "two.pt"), *OVERRIDES],
                       cwd=repo_root, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    two = load_checkpoint(last_path_for(tmp_path / "two.pt"))["history"]
    assert len(two) == len(one.history) == 2
    # Epoch 1 (two optimizer steps) agrees to float32 rounding. Later, Adam's m / sqrt(v)
    # turns rounding-level differences of near-zero gradient entries into full steps, so
    # epoch 2 agrees to 1e-3.
    for a, b, rtol in zip(one.history, two, (5e-5, 1e-3), strict=True):
        for key in ("train/total", "train/graspable", "train/joints", "val/loss/total"):
            assert np.isclose(a[key], b[key], rtol=rtol), (key, a[key], b[key])
    assert two[1]["train/total"] != two[0]["train/total"]  # it did train


def test_batch_must_split_over_processes(store_root, tmp_path, repo_root):
    script = repo_root / "tests" / "train" / "ddp_train_script.py"
    env = dict(os.environ, PYTHONPATH=str(repo_root), OMP_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2",
                        str(script), str(store_root), str(tmp_path / "x.pt"), *OVERRIDES, "train.batch_size=3"],
                       cwd=repo_root, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "train.batch_size=3" in r.stderr
