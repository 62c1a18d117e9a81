"""keep_freed_memory: large freed blocks stay in the process, so reallocating them faults no pages."""

import subprocess
import sys

import numpy as np
import pytest

SCRIPT = """
import resource, sys
import torch  # torch's CPU tensors come from malloc, like a training step's temporaries
if sys.argv[1] == "keep":
    from hgc.memory import keep_freed_memory
    assert keep_freed_memory()
for _ in range(10):  # warm-up: glibc settles its thresholds and the heap grows (the first ~5-7 fault here)
    a = torch.ones(16_000_000); del a
faults = []
for _ in range(20):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    a = torch.ones(16_000_000)  # 64 MB, above glibc's largest mmap threshold (32 MB)
    del a
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(" ".join(map(str, faults)))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc mallopt")
def test_reallocating_large_arrays_faults_no_pages_once_kept():
    def faults(mode: str) -> float:
        """The median page faults of one 64 MB allocation (the median: a stray reclaim by the
        kernel on a busy machine faults some pages back in once, not every time)."""
        r = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, check=True)
        return float(np.median([int(x) for x in r.stdout.split()]))
    plain, kept = faults("plain"), faults("keep")
    assert plain > 10_000  # every 64 MB tensor faults its pages in again (16k of 4 kB; fewer if huge)
    assert kept < plain / 10, (plain, kept)
