"""Shared object-library fixtures: one small library (one object per family) per session."""

from __future__ import annotations

import pytest

from hgc.config import FAMILIES, ObjectsConfig
from hgc.objects import ObjectLibrary, build_library

# One object per family; V-HACD only runs for the blob (the other families have exact parts).
SMALL_CFG = ObjectsConfig(num_objects=len(FAMILIES), decomposition="vhacd", max_convex_parts=12)
SEED = 7


@pytest.fixture(scope="session")
def small_cfg() -> ObjectsConfig:
    return SMALL_CFG


@pytest.fixture(scope="session")
def library_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("objlib")
    build_library(SMALL_CFG, root, SEED)
    return root


@pytest.fixture(scope="session")
def library(library_root) -> ObjectLibrary:
    return ObjectLibrary(library_root)
