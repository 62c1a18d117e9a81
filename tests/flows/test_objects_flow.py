"""``python -m flows.objects`` end to end (Prefect's ephemeral API in a temp PREFECT_HOME)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from hgc.objects import ObjectLibrary

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session

FLOW_TIMEOUT_S = 180


def _run(repo_root, *args):
    return subprocess.run([sys.executable, "-m", "flows.objects", *args], cwd=repo_root, env=dict(os.environ),
                          capture_output=True, text=True, timeout=FLOW_TIMEOUT_S)


def test_flow_builds_then_skips(repo_root, tmp_path):
    first = _run(repo_root, "--config", "conf/smoke.yaml", "--data-dir", str(tmp_path))
    assert first.returncode == 0, first.stderr[-2000:]
    lib = ObjectLibrary(tmp_path)
    assert len(lib.ids()) == 6 and lib.ids("test")
    assert (tmp_path / "objects" / "index.parquet").is_file()
    assert "built 6, skipped 0" in first.stdout
    assert "total" in first.stdout and "mug" in first.stdout

    second = _run(repo_root, "--config", "conf/smoke.yaml", "--data-dir", str(tmp_path))
    assert second.returncode == 0, second.stderr[-2000:]
    assert "built 0, skipped 6" in second.stdout


def test_bad_override_fails_with_one_line_naming_the_key(repo_root, tmp_path):
    bad = _run(repo_root, "--set", "objects.num_objectz=1", "--data-dir", str(tmp_path))
    assert bad.returncode != 0
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and "objects.num_objectz" in lines[0]
    assert not (tmp_path / "objects").exists()


def test_corrupt_mesh_fails_naming_the_file_without_a_traceback_or_half_object(repo_root, tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    (meshes / "broken.obj").write_text("garbage\n")
    data = tmp_path / "data"
    bad = _run(repo_root, "--set", "objects.num_objects=1", "--set", "objects.families=[box]", "--set",
               f"objects.import_dirs=[{meshes}]", "--data-dir", str(data))
    assert bad.returncode == 1
    err = bad.stderr.strip().splitlines()
    assert err[-1].startswith("flows.objects: failed:") and "broken.obj" in err[-1] and "import_dirs" in err[-1]
    assert "Traceback" not in bad.stderr + bad.stdout  # the message, not the stack (HGC_TRACEBACK=1 shows it)
    assert ObjectLibrary(data).ids() == ["box_000"]  # the good object is whole, the bad one absent
    assert not [p for p in (data / "objects").iterdir() if p.name.startswith((".tmp-", ".old-"))]
