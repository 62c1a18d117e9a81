"""Data stages are units that depend only on (config, seed, unit id): a run killed (SIGKILL, whole process
group) and resumed, two runs at once on one data directory, or a run on a Dask cluster (``run.runner=dask``,
a local 2-worker cluster through prefect-dask) leave the same stores as one uninterrupted local run.

Covers ``python -m flows.grasps`` (unit: one chunk of one object's trials) and ``python -m flows.scenes``
(unit: one batch of scenes). The scene runs read the grasps of the uninterrupted grasp run.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from hgc.config import load_config
from hgc.io.grasps import GRASPS_DIR, grasp_object_ids, object_dir, read_object_grasps, read_object_stats
from hgc.io.scene_trials import read_scene_trials
from hgc.io.scenes import SceneStore, split_dir
from hgc.objects import ObjectLibrary, build_library
from tests.io.test_scenes import assert_same

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session

TIMEOUT_S = 300
POLL_S = 0.05  # s between looks for the first finished unit of a run to kill
# Tiny stages: 3 objects x 3 chunks of 8 trials; 3 scenes of 2 objects, one per batch (batches 0 and 1 run
# side by side on the 2 workers, so batch 2 is still to come when the first batch lands).
OBJECTS = ["objects.num_objects=3", "objects.families=[ball, mug, cylinder]", "objects.test_fraction=0.0"]
GRASPS = ["grasps.points_per_object=16", "grasps.max_trials_per_object=24", "grasps.trials_per_chunk=8"]
SCENES = ["scenes.train_scenes=3", "scenes.scenes_per_batch=1", "scenes.objects_per_scene=2", "scenes.num_views=2",
          "scenes.trials_per_object=6", "scenes.points_per_view=1000"]
SETTINGS = OBJECTS + GRASPS + SCENES
# The uninterrupted and the resuming runs work inline (no worker processes: ~2 s less each); the killed and
# the concurrent runs use the smoke config's 2 workers, so the stores also show that the output does not
# depend on run.workers.
INLINE = "run.workers=1"
GRASP_PARTS = "*/part-*.parquet"  # under grasps/
SCENE_BATCHES = "batch-*.parquet"  # under scenes/train/: a batch's view table marks it finished
SORT_KEYS = [(k, "ascending") for k in ("point_id", "type", "sent_depth", "angle")]  # one trial per key


def _cmd(stage: str, root: Path, settings: list[str]) -> list[str]:
    cmd = [sys.executable, "-m", f"flows.{stage}", "--config", "conf/smoke.yaml", "--data-dir", str(root)]
    cmd += [a for s in SETTINGS + settings for a in ("--set", s)]
    return cmd + (["--split", "train"] if stage == "scenes" else [])


def _start(repo_root: Path, stage: str, root: Path, *settings: str, **env: str) -> subprocess.Popen:
    return subprocess.Popen(_cmd(stage, root, list(settings)), cwd=repo_root, env={**os.environ, **env},
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)


def _finish(proc: subprocess.Popen) -> str:
    try:
        out, _ = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    assert proc.returncode == 0, out[-3000:]
    return out


def _run(repo_root: Path, stage: str, root: Path, *settings: str, **env: str) -> str:
    return _finish(_start(repo_root, stage, root, *settings, **env))


def _run_two_at_once(repo_root: Path, stage: str, root: Path) -> list[str]:
    """Start two runs at once; their outputs (both must exit 0)."""
    procs = [_start(repo_root, stage, root) for _ in range(2)]
    try:
        return [_finish(p) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def _kill_after_first_unit(repo_root: Path, stage: str, root: Path, folder: Path, pattern: str) -> int:
    """Start ``stage``, SIGKILL its process group once a unit matches ``folder/pattern``; units left on disk."""
    proc = _start(repo_root, stage, root)
    deadline = time.time() + TIMEOUT_S
    while not list(folder.glob(pattern)):
        assert proc.poll() is None, f"ended before the kill: {proc.stdout.read()[-2000:]}"
        assert time.time() < deadline, "no unit written in time"
        time.sleep(POLL_S)
    assert proc.poll() is None, "the run ended before the kill: make the stage bigger"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stdout.close()
    return len(list(folder.glob(pattern)))


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


@pytest.fixture(scope="module")
def library(tmp_path_factory, repo_root):
    root = tmp_path_factory.mktemp("resume") / "library"
    build_library(load_config(repo_root / "conf" / "smoke.yaml", OBJECTS), root, seed=0)
    return root


@pytest.fixture(scope="module")
def grasp_reference(tmp_path_factory, repo_root, library):
    """The library with the grasps of one uninterrupted run."""
    root = _copy(library, tmp_path_factory.mktemp("resume") / "grasps")
    _run(repo_root, "grasps", root, INLINE)
    return root


@pytest.fixture(scope="module")
def scene_reference(tmp_path_factory, repo_root, grasp_reference):
    """:func:`grasp_reference` with the train scenes of one uninterrupted run."""
    root = _copy(grasp_reference, tmp_path_factory.mktemp("resume") / "scenes")
    _run(repo_root, "scenes", root, INLINE)
    return root


def assert_same_grasps(ref: Path, root: Path) -> None:
    """Same parts, every trial table equal (all columns, same order after sorting), no temporary files."""
    ids = ObjectLibrary(ref).ids()
    assert grasp_object_ids(root) == grasp_object_ids(ref) == ids
    for oid in ids:
        names = [sorted(p.name for p in object_dir(r, oid).glob("part-*.parquet")) for r in (ref, root)]
        assert names[0] == names[1], oid
        for p in object_dir(root, oid).glob("part-*.parquet"):
            assert pq.read_table(p).num_rows > 0, p
        assert read_object_stats(root, oid) == read_object_stats(ref, oid), oid
        a, b = (read_object_grasps(r, oid).sort_by(SORT_KEYS) for r in (ref, root))
        assert b.num_rows == a.num_rows == len(set(zip(*(b[k].to_pylist() for k, _ in SORT_KEYS), strict=True)))
        for name in a.column_names:
            assert b[name].equals(a[name]), f"{oid}: column {name} differs"
    assert not list((root / GRASPS_DIR).glob("*/.tmp-*")), "a temporary part was left behind"


def assert_same_scenes(ref: Path, root: Path) -> None:
    """Every view's arrays and the view and trial tables equal; no temporary entries left."""
    a, b = SceneStore(ref, split="train"), SceneStore(root, split="train")
    assert b.num_views == a.num_views > 0
    assert b.metadata().equals(a.metadata())
    for i in range(a.num_views):
        assert_same(a.view(i), b.view(i))
        np.testing.assert_array_equal(b.view(i).scores, a.view(i).scores)
    assert read_scene_trials(root, "train").equals(read_scene_trials(ref, "train"))
    assert not [p.name for p in split_dir(root, "train").iterdir() if p.name.startswith((".tmp-", ".old-"))]


def test_killed_grasp_run_resumes_identical(repo_root, library, grasp_reference, tmp_path):
    root = _copy(library, tmp_path / "data")
    total = len(list((grasp_reference / GRASPS_DIR).glob(GRASP_PARTS)))
    left = _kill_after_first_unit(repo_root, "grasps", root, root / GRASPS_DIR, GRASP_PARTS)
    assert 0 < left < total
    _run(repo_root, "grasps", root, INLINE)
    assert_same_grasps(grasp_reference, root)


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_two_grasp_runs_at_once_match_one_run(repo_root, library, grasp_reference, tmp_path):
    root = _copy(library, tmp_path / "data")
    outs = _run_two_at_once(repo_root, "grasps", root)
    simulated = [line for out in outs for line in out.splitlines() if re.search(r": chunk \d+/\d+ \(\d+ trials", line)]
    assert len(simulated) == len(list((root / GRASPS_DIR).glob(GRASP_PARTS))), "a chunk was simulated twice"
    assert_same_grasps(grasp_reference, root)


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_killed_scene_run_resumes_identical(repo_root, grasp_reference, scene_reference, tmp_path):
    root = _copy(grasp_reference, tmp_path / "data")
    total = len(list(split_dir(scene_reference, "train").glob(SCENE_BATCHES)))
    left = _kill_after_first_unit(repo_root, "scenes", root, split_dir(root, "train"), SCENE_BATCHES)
    assert 0 < left < total
    _run(repo_root, "scenes", root, INLINE)
    assert_same_scenes(scene_reference, root)


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_two_scene_runs_at_once_match_one_run(repo_root, grasp_reference, scene_reference, tmp_path):
    root = _copy(grasp_reference, tmp_path / "data")
    outs = _run_two_at_once(repo_root, "scenes", root)
    made = [line for out in outs for line in out.splitlines() if re.match(r"train scene \d+/\d+: ", line)]
    assert len(made) == len(set(SceneStore(root, split="train").metadata()["scene_id"].to_pylist())), \
        "a scene was made twice"
    assert_same_scenes(scene_reference, root)


@pytest.mark.slow  # ~31 s; the runner's wiring stays in the default run (tests/flows/test_dask.py)
def test_dask_runner_stores_what_one_local_run_stores(repo_root, library, grasp_reference, scene_reference,
                                                      tmp_path):
    pytest.importorskip("prefect_dask", reason='needs prefect-dask: pip install -e ".[dask]"')
    root = _copy(library, tmp_path / "data")
    info = {"PREFECT_LOGGING_LEVEL": "INFO"}  # the tasks' "<unit> on <where>" lines (flows.runners.placement)
    log = _run(repo_root, "grasps", root, "run.runner=dask", **info)
    assert_same_grasps(grasp_reference, root)
    log += _run(repo_root, "scenes", root, "run.runner=dask", **info)
    assert_same_scenes(scene_reference, root)
    units = len(ObjectLibrary(root).ids()) + len(list(split_dir(root, "train").glob(SCENE_BATCHES)))
    assert log.count("on dask worker tcp://") == units, log[-3000:]  # every unit ran in a Dask worker
