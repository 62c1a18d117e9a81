"""Which objects the library holds: ids, families, seeds and the train/test split."""

from __future__ import annotations

import math
from pathlib import Path

from hgc.config import Config, ObjectsConfig
from hgc.objects.importer import find_mesh_files, slugify
from hgc.objects.record import IMPORTED_FAMILY, ObjectSpec
from hgc.rng import derive_seed, make_rng


def objects_config(cfg: Config | ObjectsConfig) -> ObjectsConfig:
    """The objects section of a full config, or the section itself."""
    return cfg.objects if isinstance(cfg, Config) else cfg


def _round_half_up(x: float) -> int:
    return int(math.floor(x + 0.5))


def _split(ids: list[str], fraction: float, seed: int, group: str) -> set[str]:
    """Test ids: round(fraction * len(ids)) of ``ids`` drawn by the group's seeded rng."""
    n_test = min(len(ids), _round_half_up(fraction * len(ids)))
    if n_test == 0:
        return set()
    rng = make_rng(seed, "objects", "split", group)
    return {str(x) for x in rng.choice(sorted(ids), size=n_test, replace=False)}


def plan_library(cfg: Config | ObjectsConfig, seed: int) -> list[ObjectSpec]:
    """The deterministic list of objects for a config and run seed, sorted by id.

    Procedural objects take ``cfg.families`` round-robin: object k is family
    ``families[k % F]`` with id ``<family>_<k // F:03d>``. Imported meshes get the id
    ``<import folder name>_<mesh name>`` (see ``hgc.objects.importer``). Each object's seed
    is ``derive_seed(seed, "objects", object_id)``.

    Split: per family (all imported meshes of one folder count as one family),
    round(test_fraction * count) objects, half rounded up, are "test", drawn with
    ``make_rng(seed, "objects", "split", family)``. If that leaves no procedural test object
    although test_fraction > 0 and there are at least two procedural objects (tiny configs
    with one object per family), one is drawn from all of them. ``import_split`` "train" or
    "test" puts every imported mesh in that split.

    Raises:
        MeshImportError: an import folder is missing or holds no mesh.
        ValueError: two objects would get the same id (names both sources).
    """
    ocfg = objects_config(cfg)
    fams = tuple(dict.fromkeys(ocfg.families))  # a family listed twice would repeat ids
    groups: dict[str, list[str]] = {}
    for k in range(ocfg.num_objects):
        fam = fams[k % len(fams)]
        groups.setdefault(fam, []).append(f"{fam}_{k // len(fams):03d}")
    test: set[str] = set()
    for fam, ids in groups.items():
        test |= _split(ids, ocfg.test_fraction, seed, fam)
    procedural = sorted(i for ids in groups.values() for i in ids)
    if not test and ocfg.test_fraction > 0 and len(procedural) >= 2:
        test = _split(procedural, 1.0 / len(procedural), seed, "fallback")
    specs = {oid: ObjectSpec(oid, fam, derive_seed(seed, "objects", oid), "test" if oid in test else "train")
             for fam, ids in groups.items() for oid in ids}
    origin = {oid: f"family {spec.family}" for oid, spec in specs.items()}
    for folder in ocfg.import_dirs:
        prefix = slugify(Path(folder).expanduser().resolve().name)
        sources = find_mesh_files(Path(folder).expanduser())
        ids = [f"{prefix}_{s.name}" for s in sources]
        imported_test = (set(ids) if ocfg.import_split == "test" else set() if ocfg.import_split == "train"
                         else _split(ids, ocfg.test_fraction, seed, f"{IMPORTED_FAMILY}:{prefix}"))
        for oid, src in zip(ids, sources, strict=True):
            if oid in specs:
                raise ValueError(f"objects.import_dirs: object id {oid!r} from {src.path} is already taken by "
                                 f"{origin[oid]}; rename the file or folder")
            specs[oid] = ObjectSpec(oid, IMPORTED_FAMILY, derive_seed(seed, "objects", oid),
                                    "test" if oid in imported_test else "train", str(src.path))
            origin[oid] = str(src.path)
    return [specs[k] for k in sorted(specs)]
