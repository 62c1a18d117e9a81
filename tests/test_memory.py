"""keep_freed_memory: large freed blocks stay in the process, so reallocating them faults no pages."""

import subprocess
import sys

import pytest

SCRIPT = """
import resource, sys
import torch  # torch's CPU tensors come from malloc, like a training step's temporaries
if sys.argv[1] == "keep":
    from hgc.memory import keep_freed_memory
    assert keep_freed_memory()
for _ in range(3):  # warm-up: the heap grows once
    a = torch.ones(16_000_000); del a
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    a = torch.ones(16_000_000)  # 64 MB, above glibc's largest mmap threshold (32 MB)
    del a
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc mallopt")
def test_reallocating_large_arrays_faults_no_pages_once_kept():
    def faults(mode: str) -> int:
        r = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, check=True)
        return int(r.stdout.strip())
    plain, kept = faults("plain"), faults("keep")
    assert plain > 20 * 10_000  # every 64 MB tensor faults its pages in again (16k of 4 kB; fewer if huge)
    assert kept < plain / 3  # measured here: 312k against 78k
