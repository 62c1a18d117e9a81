"""Evaluation scenes made from a seed: new unlabelled test scenes of the library's test split
or of a folder of user meshes.

Layout under the data directory::

    benchmarks/<folder-slug>/objects/           the library imported from a user folder (objects_dir)
    benchmarks/<name>/scenes/test/              the scenes (``hgc.io.SceneStore(root, "test")``)
    benchmarks/<name>/settings.json             what the name's key stands for
    benchmarks/<name>/labelled/scenes/test/     the same views with labels, made for the oracle
                                                (``hgc.labels.benchmark``: labels are the labels stage's)

``<name>`` = ``<source>-<layout>-<objects per scene>-seed<seed>-<key>``, ``<source>`` being
``test-split`` or the folder's slug, e.g. ``test-split-dense-10-seed7-3f2a9c1e``; ``<key>``
hashes every ``scenes.*`` setting that shapes the scenes (:data:`SHAPING_SETTINGS`) and the
object pool, so changing one makes new scenes instead of reusing old ones. Scene ``k`` draws
everything (objects, drop, cameras, noise, point sample) from ``make_rng(seed, "eval",
<name without its key>, k)``, so it is the same for any number of scenes and any key; views
carry no labels (graspable
and labelled all False, NaN poses) until ``hgc.labels.benchmark.label_benchmark`` labels them
(in-scene executions, as the scenes stage does). Batches of ``scenes.scenes_per_batch`` scenes are
written atomically; a re-run keeps the finished batches that hold the scenes asked for.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path

from hgc.config import Config
from hgc.io.scenes import SceneStore, finished_batches, write_scene_batch
from hgc.objects import MeshImportError, ObjectLibrary, build_library, find_mesh_files
from hgc.objects.importer import slugify
from hgc.rng import make_rng
from hgc.sim.scene_views import batch_scenes, render_views, settle_objects

BENCHMARKS_DIR = "benchmarks"
SPLIT = "test"  # the split the scenes are stored as (the objects are novel: never trained on)
TEST_SPLIT_SOURCE = "test-split"  # <source> of scenes made of the library's test split
# scenes.* settings that shape a benchmark's scenes (drop, cameras, depth images, clouds) and
# so key its folder. The others only label scenes or count and batch them: NOT_SHAPING.
# tests/eval/test_benchmark.py checks that every scenes setting is in exactly one of the two.
SHAPING_SETTINGS = ("layout", "table_half_extent", "pile_extent", "spread_extent", "region_jitter", "crop_extent",
                    "crop_margin", "drop_height", "max_settle_time", "settle_speed", "max_resamples", "num_views",
                    "width", "height", "fovy", "camera_distance", "camera_elevation", "depth_noise", "renderer",
                    "points_per_view", "workspace", "sensor", "depth_filter")
# Shaping settings added after benchmarks were stored: in the key only when not at this default,
# so the folders stored before keep their names.
KEYED_IF_CHANGED = {"sensor": "gaussian", "depth_filter": "none"}
NOT_SHAPING = ("train_scenes", "test_scenes", "scenes_per_batch", "objects_per_scene",  # in the name itself
               "label_radius", "table_negative_rate", "trials_per_object", "max_approach_tilt", "robustness_trials",
               "execution", "arm")
KEY_LENGTH = 8  # hex digits of the settings hash in the folder name


def settings_key(cfg: Config, pool: list[str]) -> tuple[str, dict]:
    """(key, settings): a short hash of the shaping ``scenes.*`` settings and the object pool."""
    settings = {k: getattr(cfg.scenes, k) for k in SHAPING_SETTINGS
                if KEYED_IF_CHANGED.get(k, object()) != getattr(cfg.scenes, k)}
    settings = json.loads(json.dumps(settings))  # tuples -> lists, as the file stores them
    settings["object_pool"] = sorted(pool)
    digest = hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()
    return digest[:KEY_LENGTH], settings


def benchmark_name(source: str, layout: str, objects_per_scene: int, seed: int, key: str | None) -> str:
    """``<source>-<layout>-<objects per scene>-seed<seed>-<key>``, the benchmark's folder name
    (``key`` None: the name without it, which names the scenes' random stream)."""
    name = f"{source}-{layout}-{objects_per_scene}-seed{seed}"
    return name if key is None else f"{name}-{key}"


def library_root(data_dir: str | Path, objects_dir: str | Path | None = None) -> Path:
    """The data directory whose ``objects/`` holds the benchmark's objects: ``data_dir`` for the
    library's test split, ``<data_dir>/benchmarks/<folder-slug>`` for a folder of user meshes."""
    if objects_dir is None:
        return Path(data_dir)
    return Path(data_dir) / BENCHMARKS_DIR / slugify(Path(objects_dir).expanduser().resolve().name)


def import_objects(cfg: Config, data_dir: str | Path, objects_dir: str | Path,
                   log: Callable[[str], None] = print) -> ObjectLibrary:
    """Import every mesh of ``objects_dir`` (.obj/.stl/.ply, recursive) as a test object.

    The objects stage's own plan and build (``hgc.objects.build_library``) with ``cfg.objects``
    set to no procedural objects, ``import_dirs = [objects_dir]`` and ``import_split = test``;
    units, repair and masses as in ``hgc.objects.importer`` (a mesh that is not watertight
    after repair takes its mass from its convex hull and is decomposed as it is). Objects
    already built there are kept. The library goes to :func:`library_root`.

    Raises:
        MeshImportError: a missing folder, a folder without meshes, or a mesh that cannot be
            imported; the message names the folder or file and what to do.
    """
    folder = Path(objects_dir).expanduser()
    hint = "point objects_dir (--objects-dir) at a folder of .obj/.stl/.ply meshes, one object per file"
    try:
        find_mesh_files(folder)
    except MeshImportError as e:
        raise MeshImportError(f"{e}; {hint}") from e
    ocfg = cfg.objects.replace(num_objects=0, import_dirs=(str(folder),), import_split="test")
    root = library_root(data_dir, folder)
    try:
        build_library(ocfg, root, cfg.run.seed, progress=log)
    except MeshImportError as e:
        raise MeshImportError(f"{e}; fix or remove that file in {folder}, or set objects.import_units / "
                              "objects.min_extent / objects.max_extent") from e
    return ObjectLibrary(root)


def scenes_config(cfg: Config, layout: str | None = None, objects_per_scene: int | None = None) -> Config:
    """``cfg`` with ``scenes.layout`` / ``scenes.objects_per_scene`` replaced where given (validated)."""
    changes = {k: v for k, v in (("layout", layout), ("objects_per_scene", objects_per_scene)) if v is not None}
    return cfg.replace(scenes=cfg.scenes.replace(**changes)) if changes else cfg


def novel_pool(library: ObjectLibrary, where: str | Path) -> list[str]:
    """The library's test objects; FileNotFoundError names ``where`` when there are none."""
    pool = library.ids(SPLIT)
    if not pool:
        raise FileNotFoundError(f"{where}: no test-split objects in the library {library.folder}; build it with "
                                "`python -m flows.objects` (objects.test_fraction > 0) or pass a folder of meshes")
    return pool


def _stored_scene_ids(root: Path) -> dict[int, set[str]]:
    """Scene ids per finished batch of the benchmark at ``root``."""
    if not finished_batches(root, SPLIT):
        return {}
    meta = SceneStore(root, SPLIT).metadata()
    out: dict[int, set[str]] = {}
    for b, s in zip(meta["batch"].to_pylist(), meta["scene_id"].to_pylist(), strict=True):
        out.setdefault(int(b), set()).add(s)
    return out


def build_eval_scenes(cfg: Config, data_dir: str | Path, seed: int, num_scenes: int,
                      objects_dir: str | Path | None = None, layout: str | None = None,
                      objects_per_scene: int | None = None, log: Callable[[str], None] = print) -> tuple[str, str]:
    """Make (or finish) ``num_scenes`` unlabelled evaluation scenes and store their views.

    Args:
        cfg: full config; ``scenes`` gives the drop, cameras, image and cloud settings.
        data_dir: data directory; objects come from its library's test split, or from
            ``objects_dir`` imported by :func:`import_objects`.
        seed: the benchmark seed (not ``run.seed``): the same cfg and seed give the same scenes.
        num_scenes: scenes 0..num_scenes-1.
        layout: "dense" or "structured"; None = ``scenes.layout``.
        objects_per_scene: None = ``scenes.objects_per_scene``; at most the number of test objects.
        log: one line per scene.
    Returns:
        (root, split) for ``hgc.io.SceneStore(root, split)``; the objects are in
        ``ObjectLibrary(library_root(data_dir, objects_dir))``.
    Raises:
        MeshImportError: a bad objects_dir or mesh (names it). FileNotFoundError: no test objects.
        SettleError: a scene's objects would not come to rest (names the settings).
    """
    if num_scenes < 1:
        raise ValueError(f"num_scenes: must be >= 1, got {num_scenes}")
    if objects_dir is None:
        library, source = ObjectLibrary(data_dir), TEST_SPLIT_SOURCE
    else:
        library = import_objects(cfg, data_dir, objects_dir, log)
        source = library.root.name
    pool = novel_pool(library, objects_dir or data_dir)
    cfg = scenes_config(cfg, layout, objects_per_scene)
    sc = cfg.scenes
    count = min(sc.objects_per_scene, len(pool))
    key, settings = settings_key(cfg, pool)
    name = benchmark_name(source, sc.layout, count, seed, key)
    stream = benchmark_name(source, sc.layout, count, seed, None)  # the random stream: the name without its key
    root = Path(data_dir) / BENCHMARKS_DIR / name
    root.mkdir(parents=True, exist_ok=True)
    (root / "settings.json").write_text(json.dumps({"seed": seed, "objects_per_scene": count, **settings},
                                                   indent=1) + "\n")
    stored = _stored_scene_ids(root)
    batches = -(-num_scenes // sc.scenes_per_batch)
    for b in range(batches):
        ks = batch_scenes(num_scenes, sc.scenes_per_batch, b)
        scene_ids = [f"{name}-{k:05d}" for k in ks]
        if stored.get(b) == set(scene_ids):
            continue
        views = []
        for k, scene_id in zip(ks, scene_ids, strict=True):
            rng = make_rng(seed, "eval", stream, k)
            ids, records, settled = settle_objects(library, pool, count, sc, rng)
            v = render_views(records, ids, settled, cfg, rng, scene_id)
            views += v
            log(f"{name} scene {k + 1}/{num_scenes}: {len(ids)} objects, {len(v)} views")
        write_scene_batch(root, SPLIT, b, views)
    return str(root), SPLIT
