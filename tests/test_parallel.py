"""Worker processes: work runs in another process and comes back; errors come back too."""

import os

import pytest

from hgc import parallel


def _pid_and_square(x: int) -> tuple[int, int]:
    return os.getpid(), x * x


def _fail(name: str) -> None:
    raise ValueError(f"{name}: bad value")


def test_work_runs_in_worker_processes_and_inline():
    futures = [parallel.submit(_pid_and_square, k, workers=2) for k in range(6)]
    results = [f.result(timeout=120) for f in futures]
    assert [r[1] for r in results] == [k * k for k in range(6)]
    assert os.getpid() not in {r[0] for r in results}
    inline = parallel.submit(_pid_and_square, 3, workers=1).result()
    assert inline == (os.getpid(), 9)


def test_errors_reach_the_caller():
    with pytest.raises(ValueError, match="objects.density: bad value"):
        parallel.submit(_fail, "objects.density", workers=2).result(timeout=120)
    with pytest.raises(ValueError, match="inline: bad value"):
        parallel.submit(_fail, "inline", workers=1).result()
    parallel.shutdown()
