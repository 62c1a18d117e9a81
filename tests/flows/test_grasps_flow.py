"""``python -m flows.grasps`` end to end: contract, summary table, skip when done."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from hgc.config import load_config
from hgc.io.grasps import GRASPS_DIR, grasp_object_ids, read_object_grasps
from hgc.objects import ObjectLibrary, build_library

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session

TIMEOUT_S = 300
# Two objects, 40 trials each: the flow's path, not the physics (tests/grasps holds those checks).
SETTINGS = ["objects.num_objects=2", "objects.families=[mug, ball]", "objects.test_fraction=0.0",
            "grasps.max_trials_per_object=40", "grasps.trials_per_chunk=20"]


def _flow(repo_root, data_dir, *extra):
    sets = [a for s in SETTINGS for a in ("--set", s)]
    return [sys.executable, "-m", "flows.grasps", "--config", "conf/smoke.yaml", "--data-dir", str(data_dir), *sets,
            *extra]


@pytest.fixture(scope="module")
def library(tmp_path_factory, repo_root):
    root = tmp_path_factory.mktemp("lib")
    build_library(load_config(repo_root / "conf" / "smoke.yaml", SETTINGS), root, seed=0)
    return root


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_flow_stores_every_object_then_skips(repo_root, library):
    """A kill mid-run and the resume are tested in tests/flows/test_resume.py."""
    done = subprocess.run(_flow(repo_root, library), cwd=repo_root, env=dict(os.environ), capture_output=True,
                          text=True, timeout=TIMEOUT_S)
    assert done.returncode == 0, done.stderr[-3000:]
    base = library / GRASPS_DIR
    lib = ObjectLibrary(library)
    assert grasp_object_ids(library) == lib.ids()
    assert not list(base.glob("*/.tmp-*"))
    smoke = load_config(repo_root / "conf" / "smoke.yaml", SETTINGS).grasps
    for oid in lib.ids():
        t = read_object_grasps(library, oid)
        assert 0 < t.num_rows <= smoke.max_trials_per_object
        assert len(set(zip(t["point_id"].to_pylist(), t["type"].to_pylist(), t["depth"].to_pylist(),
                           t["angle"].to_pylist(), strict=True))) == t.num_rows  # no trial stored twice
        q = np.asarray(t["quaternion"].to_pylist())
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
    assert "success" in done.stdout and "medium_wrap" in done.stdout  # the summary table

    contract = subprocess.run([sys.executable, str(repo_root.parent / "shared" / "checks" / "contract.py"), "grasps",
                               str(library)], cwd=repo_root, capture_output=True, text=True)
    if (repo_root.parent / "shared" / "checks" / "contract.py").is_file():
        assert contract.returncode == 0, contract.stderr[-2000:]

    again = subprocess.run(_flow(repo_root, library), cwd=repo_root, env=dict(os.environ), capture_output=True,
                           text=True, timeout=TIMEOUT_S)
    assert again.returncode == 0
    assert f"{len(lib.ids())} objects, 0 simulated now" in again.stdout


def test_missing_library_fails_with_one_line(repo_root, tmp_path):
    r = subprocess.run(_flow(repo_root, tmp_path), cwd=repo_root, env=dict(os.environ), capture_output=True,
                       text=True, timeout=TIMEOUT_S)
    assert r.returncode != 0
    assert len(r.stderr.strip().splitlines()) == 1 and "flows.objects" in r.stderr
