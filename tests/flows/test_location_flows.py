"""The objects and grasps flows through a URL data directory (``hgc.io.location``): run in-process
on a ``memory://`` data directory (fsspec's in-process filesystem), so no object store or network
is needed. The URL store itself: tests/io/test_location.py.
"""

from __future__ import annotations

import fsspec
import pytest

from hgc.config import load_config
from hgc.io import read_object_grasps
from hgc.io.location import DataLocation

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session


@pytest.mark.slow  # ~11 s (the default run's budget); the URL store itself: the tests above
def test_flows_round_trip_through_a_memory_filesystem(repo_root, memory_url, tmp_path, monkeypatch):
    from flows.grasps import grasps_flow
    from flows.objects import objects_flow

    cfg = load_config(repo_root / "conf" / "smoke.yaml", [
        "objects.num_objects=2", "objects.families=[box, cylinder]", "run.workers=1",
        "grasps.points_per_object=16", "grasps.max_trials_per_object=30", "grasps.trials_per_chunk=15"])
    monkeypatch.setenv("HGC_CACHE", str(tmp_path / "first"))
    objects_flow(cfg.objects, cfg.run.seed, memory_url)
    first = grasps_flow(cfg, memory_url, "all")
    assert first["simulated"] == 2

    fs, root = fsspec.core.url_to_fs(memory_url)
    files = [p[len(root) + 1:] for p in fs.find(root)]
    assert "objects/index.parquet" in files
    ids = sorted({p.split("/")[1] for p in files if p.startswith("objects/") and p.endswith("/meta.json")})
    assert len(ids) == 2
    assert {f"grasps/object_id={oid}/part-00000.parquet" for oid in ids} <= set(files)
    assert not [p for p in files if any(part.startswith((".", "_tmp")) for part in p.split("/"))]
    mirror = DataLocation.of(memory_url).local

    monkeypatch.setenv("HGC_CACHE", str(tmp_path / "second"))  # another machine: an empty mirror
    fresh = DataLocation.of(memory_url)
    assert fresh.local != mirror and fresh.pull() == len(files)
    for oid in ids:
        assert read_object_grasps(fresh.local, oid).equals(read_object_grasps(mirror, oid))
    again = grasps_flow(cfg, memory_url, "all")
    assert again["simulated"] == 0 and again["skipped"] == 2
    assert fresh.pull() == 0
