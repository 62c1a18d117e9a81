"""Seeded random generators: every random choice in hgc draws from one of these.

A stage asks for a generator keyed by the run seed and a few names (stage, object id,
chunk); the same seed and names always give the same stream, whatever the order in which
parallel workers run.
"""

from __future__ import annotations

import hashlib

import numpy as np


def derive_seed(seed: int, *names: object) -> int:
    """A 64-bit integer seed from a root seed and names, stable across runs and platforms."""
    text = "/".join([str(int(seed))] + [str(n) for n in names])
    return int.from_bytes(hashlib.blake2b(text.encode(), digest_size=8).digest(), "little")


def make_rng(seed: int, *names: object) -> np.random.Generator:
    """A generator for the stream named by ``names`` under the root ``seed``."""
    return np.random.default_rng(derive_seed(seed, *names))
