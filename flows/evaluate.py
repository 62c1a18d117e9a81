"""Evaluate a grasp method in MuJoCo on test scenes of novel objects (Prefect flow, tracked in MLflow).

    python -m flows.evaluate [--config ...] [--checkpoint PATH|models:/NAME/VERSION]
        [--method hgc|graspit|oracle|random] [--scenes N] [--seed S] [--objects-dir DIR]
        [--mode approach|placed|dexgraspbench[,...]] [--friction MU[,...]] [--clearing]
        [--out results.json]

Scenes:
- default: the stored test split in ``--data-dir`` (``python -m flows.scenes``, seed
  ``run.seed``, labelled: the only scenes the ``oracle`` can run on);
- ``--seed S``: new scenes of the library's test objects, built from S into
  ``<data-dir>/benchmarks/`` (``hgc.eval.benchmark``; a re-run reuses them);
- ``--objects-dir DIR``: new scenes of the meshes in DIR (.obj/.stl/.ply, any units),
  imported into ``<data-dir>/benchmarks/<folder>/`` first.
``--scenes N`` uses N scenes (default ``evaluate.scenes``; 0 = every stored one).

Per view and object the best ``evaluate.per_object`` grasps are executed by the data
stages' execution (``hgc.eval.protocol``; ``--mode placed``: the paper's looser mode,
``--mode dexgraspbench``: DexGraspBench's triple and force test). Several modes and
frictions (``--mode approach,dexgraspbench --friction 0.3,1.0``) judge the same grasps,
proposed once per view, under every combination: one MLflow run and one row each, listed
in the JSON's ``protocols``; the top-level figures are the first combination's.
Prints a table, writes JSON (``method``, ``success_rate``, ``completion_rate``,
``interpenetration_cm3``, ``time_per_view_s``, ``attempts``, ``objects``, ``scenes``, the
grasp figures and per type), the grasps as pre-grasp / grasp / squeeze triples (``.npz``
beside the JSON, ``hgc.eval.export``), and logs an MLflow run (experiment
``hgc-evaluate``) with both as artifacts, and pictures of the first ``evaluate.pictures``
views' executed grasps (``hgc.eval.pictures``; beside the JSON in ``<out>-pictures/``) and, with
``evaluate.replays``, GIFs of the first lifted and the first dropped (or else failed) attempt (``hgc.eval.replay``;
watch any other with ``hgc replay <out> --attempt N``). ``evaluate.segmentation=clusters``
chooses per cluster found in the cloud instead of per stored object (``hgc.geometry.segmentation``).
``--clearing`` runs the sequential clearing mode
instead (``hgc.eval.clearing``). Without ``--checkpoint`` the shipped model is used.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np
from prefect import flow, task

from flows import storage
from flows.cli import StageArgs, make_parser, run_main
from flows.served import with_served
from hgc.config import Config
from hgc.eval.benchmark import BENCHMARKS_DIR
from hgc.eval.protocol import MODES, evaluate_views, pick_per_object, summarize
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.io.objects import OBJECTS_DIR
from hgc.io.objects import objects_dir as objects_dir_of
from hgc.io.scenes import SCENES_DIR, stored_views
from hgc.objects import ObjectLibrary
from hgc.tracking import DEFAULT_TRACKING_URI, Tracker, local_checkpoint

EXPERIMENT = "hgc-evaluate"
METHODS = ("hgc", "graspit", "oracle", "random")
READS = (OBJECTS_DIR, f"{SCENES_DIR}/test", BENCHMARKS_DIR)  # what an evaluation reads of the data directory


def evaluation_scenes(cfg: Config, data_dir: str, scenes: int | None, seed: int | None,
                      objects_dir: str | None) -> tuple[str, str]:
    """(scene root, object-library root) of the scenes to evaluate on; builds new ones when asked."""
    if objects_dir is None and seed is None:
        return data_dir, data_dir
    from hgc.eval.benchmark import build_eval_scenes, library_root

    if objects_dir is None and not objects_dir_of(data_dir).is_dir():
        ensure_library(cfg, data_dir)

    root, _ = build_eval_scenes(cfg, data_dir, seed if seed is not None else cfg.run.seed,
                                scenes or cfg.scenes.test_scenes, objects_dir=objects_dir)
    return str(root), str(library_root(data_dir, objects_dir))


def ensure_library(cfg: Config, data_dir: str, log=print) -> None:
    """Build the config's object library into ``data_dir`` (new scenes need its test objects)."""
    import time

    from hgc.objects import build_library

    log(f"{data_dir}: no object library; building the config's ({cfg.objects.num_objects} objects, seed "
        f"{cfg.run.seed}, what `python -m flows.objects` builds) for the new scenes' test objects", flush=True)
    t0 = time.perf_counter()
    built = build_library(cfg, data_dir, seed=cfg.run.seed)
    log(f"object library built in {time.perf_counter() - t0:.0f} s ({len(built.built)} objects)", flush=True)


def scene_count(cfg: Config, scenes: int | None) -> int | None:
    """Scenes to evaluate on: ``scenes`` if given, else ``evaluate.scenes`` (None = every stored one)."""
    return scenes if scenes is not None else (cfg.evaluate.scenes or None)


def write_results(out: dict, path: str | Path) -> Path:
    """The results as JSON at ``path``, whole or not at all (written beside it, then renamed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    tmp.write_text(json.dumps(out, indent=1) + "\n")
    os.replace(tmp, path)
    return path


def evaluation_views(root: str, scenes: int | None) -> tuple[SceneStore, list[int]]:
    """The test-split store under ``root`` and the view indices of its first ``scenes`` scenes."""
    return stored_views(root, "test", scenes, hint="pass --seed to build new evaluation scenes")


def make_method(cfg: Config, method: str, checkpoint: str | None, library: ObjectLibrary, seed: int):
    """The method's proposer: view -> GraspSet, ranked."""
    from hgc.eval import methods

    hand = load_hand(cfg.hand.name)
    ev = cfg.evaluate
    if method == "hgc":
        return methods.hgc_method_from_config(methods.evaluation_predictor(checkpoint, ev, cfg.train.device), hand,
                                              cfg, methods.evaluation_scorer(ev, cfg.train.device))
    if method == "graspit":
        from hgc.eval.graspit import graspit_method

        return graspit_method(hand, library, seed, proposals=ev.graspit_proposals, steps=ev.graspit_steps)
    if method == "oracle":
        return methods.oracle_method()
    from hgc.grasps.encoding import GraspCodec

    return methods.random_method(GraspCodec.from_hand(hand), seed)


Protocol = tuple[str, float | None]  # (evaluate.mode, evaluate.friction)


def protocols_of(cfg: Config, modes: str | None = None, frictions: str | None = None) -> list[Protocol]:
    """Every (mode, friction) of comma-separated ``modes`` x ``frictions`` (None: the config's one)."""
    ms = [m.strip() for m in modes.split(",")] if modes else [cfg.evaluate.mode]
    for m in ms:
        if m not in MODES:
            raise ValueError(f"--mode {m}: use one or more of {', '.join(MODES)}, comma-separated")
    if frictions:
        try:
            fs = [float(f) for f in frictions.split(",")]
        except ValueError:
            raise ValueError(f"--friction {frictions}: comma-separated numbers > 0, e.g. 0.3,0.5,0.7,1.0") from None
        if any(not f > 0 for f in fs):
            raise ValueError(f"--friction {frictions}: every friction must be > 0")
    else:
        fs = [cfg.evaluate.friction]
    return [(m, f) for m in ms for f in fs]


def protocol_name(mode: str, friction: float | None) -> str:
    return mode if friction is None else f"{mode}, friction {friction:g}"


def memoized(propose):
    """``propose`` asked once per view (by view id): later protocols judge the same grasps."""
    seen: dict[str, object] = {}

    def once(view):
        if view.view_id not in seen:
            seen[view.view_id] = propose(view)
        return seen[view.view_id]
    return once


def replayed_outcomes(attempts) -> tuple[str, ...]:
    """The outcomes whose first attempt an evaluation replays: lifted and dropped, or, with no
    drop, the first failure there was (a collision, no contact, ...)."""
    seen = [a.outcome for a in attempts]
    failed = "dropped" if "dropped" in seen else next((o for o in seen if o != "lifted"), None)
    return ("lifted",) + ((failed,) if failed else ())


@task(task_run_name="evaluate-{method}")
def evaluate_task(cfg: Config, scene_root: str, library_root: str, method: str, checkpoint: str | None,
                  scenes: int | None, seed: int, export: str | None, pictures_dir: str,
                  protocols: list[Protocol] | None = None) -> list[dict]:
    """One summary per protocol (default: the config's mode and friction), the same grasps judged by each."""
    protocols = protocols or [(cfg.evaluate.mode, cfg.evaluate.friction)]
    hand = load_hand(cfg.hand.name)
    store, indices = evaluation_views(scene_root, scenes)
    library = ObjectLibrary(library_root)
    if method == "oracle" and not any(store.view(i).labelled.any() for i in indices):
        from hgc.eval.benchmark import label_benchmark

        print(f"{scene_root}: the oracle needs labels; labelling these scenes by executing grasps in them "
              "(as the scenes stage does)", flush=True)
        scene_root = label_benchmark(cfg, scene_root, library_root)
        store, indices = evaluation_views(scene_root, scenes)
        labelled_by_request = scene_root
    else:
        labelled_by_request = None
    method_propose = memoized(make_method(cfg, method, checkpoint, library, seed))
    from hgc.eval.methods import view_segmenter

    segment = view_segmenter(cfg.evaluate, cfg.run.seed)  # None: the stored segmentation
    pictured = {store.view(i).view_id: i for i in indices[:cfg.evaluate.pictures]}
    shown: dict[int, tuple] = {}  # view index -> (the grasps executed there, the labels they were chosen by)

    def propose(view):
        grasps = method_propose(view)
        if view.view_id in pictured:  # kept, so the pictures show these grasps without proposing again
            picked = [k for _, k in pick_per_object(grasps, view.object_index, cfg.evaluate.per_object)]
            shown[pictured[view.view_id]] = (grasps.select(np.array(picked, dtype=int)), view.object_index)
        return grasps

    outs, first = [], None
    for mode, friction in protocols:
        print(f"protocol {protocol_name(mode, friction)}", flush=True)
        result = evaluate_views(store, indices, hand, library, propose, cfg.scenes.table_half_extent,
                                per_object=cfg.evaluate.per_object, mode=mode, friction=friction, log=print,
                                segment=segment)
        if first is None:
            first = result
        else:  # proposed once, in the first protocol: that is the method's time
            result["propose_s"] = first["propose_s"]
        outs.append(summarize(method, result, hand.type_names))
    out, result = outs[0], first
    if shown:
        from hgc.eval.pictures import view_pictures

        out["pictures"] = [str(p) for i, (grasps, labels) in sorted(shown.items())
                           for p in view_pictures(scene_root, "test", i, grasps, hand, cfg.scenes.table_half_extent,
                                                  pictures_dir, library_root, labels if segment else None)]
    if cfg.evaluate.replays and result["attempts"]:
        from hgc.eval.replay import replay_examples

        mode, friction = protocols[0]
        out["replays"] = [str(p) for p in replay_examples(result["attempts"], store, library, hand,
                                                          cfg.scenes.table_half_extent, pictures_dir, mode, friction,
                                                          replayed_outcomes(result["attempts"]))]
    if export:
        from hgc.eval.export import export_attempts

        out["grasps_file"] = str(export_attempts(export, hand, result["attempts"]))
    if labelled_by_request:
        for o in outs:
            o["labelled_scene_root"] = labelled_by_request
    return outs


@task(task_run_name="clearing-{method}")
def clearing_task(cfg: Config, data_dir: str, method: str, checkpoint: str | None, seed: int) -> dict:
    from hgc.eval.clearing import run_clearing

    propose = make_method(cfg, method, checkpoint, ObjectLibrary(data_dir), seed)
    out = run_clearing(cfg, data_dir, propose, seed, counts=tuple(cfg.evaluate.clearing_counts),
                       scenes_per_setting=cfg.evaluate.clearing_scenes, log=print)
    return {"method": method, **out}


def _track(tracking_uri: str, method: str, params: dict, out: dict, files: list[tuple[str, str | None]]) -> str:
    """One MLflow run: params, the numeric results as metrics, results.json, and (file, artifact folder) pairs."""
    with Tracker.start(tracking_uri, EXPERIMENT, tags={"stage": "evaluate", "method": method}) as tracker:
        tracker.log_params(params)
        flat = {k: v for k, v in out.items() if isinstance(v, int | float) and not isinstance(v, bool)}
        for key in ("success_rate", "completion_rate"):  # the 95% intervals as two metrics each
            if out.get(f"{key}_ci95"):
                flat[f"{key}_ci95_low"], flat[f"{key}_ci95_high"] = out[f"{key}_ci95"]
        tracker.log_metrics(flat, step=0)
        tracker.log_dict(out, "results.json")
        for f, folder in files:
            tracker.log_artifact(f, folder)
        return tracker.run_id


@flow(name="hgc-evaluate")
def evaluate_flow(cfg: Config, data_dir: str = "data", method: str = "hgc", checkpoint: str | None = None,
                  scenes: int | None = None, seed: int | None = None, objects_dir: str | None = None,
                  export: str | None = None, tracking_uri: str = DEFAULT_TRACKING_URI,
                  pictures_dir: str | None = None, protocols: list[Protocol] | None = None) -> dict:
    """The evaluation; returns the first protocol's summary, every protocol's in ``protocols``
    (each with its ``mlflow_run_id``)."""
    cfg = with_served(cfg)  # a served run's --param cfg=... on top of the served config
    scenes = scene_count(cfg, scenes)
    pictures_dir = pictures_dir or tempfile.mkdtemp(prefix="hgc-pictures-")
    location = storage.pulled(data_dir, *READS)  # a remote data_dir: work on its local mirror
    scene_root, library_root = evaluation_scenes(cfg, str(location.local), scenes, seed, objects_dir)
    method_seed = cfg.run.seed if seed is None else seed
    outs = evaluate_task(cfg, scene_root, library_root, method, checkpoint, scenes, method_seed, export, pictures_dir,
                         protocols)
    storage.push(location, location.local / BENCHMARKS_DIR, export, pictures_dir)  # those written in the data dir
    settings = cfg.to_dict()["evaluate"]  # what it ran with (the planner's budget, ...)
    for n, out in enumerate(outs):
        out["scene_root"] = str(Path(scene_root).resolve())  # what hgc replay rebuilds an attempt's scene from
        out["library_root"] = str(Path(library_root).resolve())
        out["table_half_extent"] = cfg.scenes.table_half_extent
        out["evaluate"] = settings
        params = {"method": method, "checkpoint": checkpoint or "shipped", "scenes": out["scenes"],
                  "views": out["views"], "seed": method_seed, "data.dir": data_dir, "objects_dir": objects_dir or "",
                  "mode": out["mode"], "friction": out["friction"] if out["friction"] is not None else "as built",
                  "evaluate": settings}
        files = [] if n else ([(export, None)] if export else []) + [(p, "pictures") for p in out.get("pictures", [])] \
            + [(p, "replays") for p in out.get("replays", [])]
        out["mlflow_run_id"] = _track(tracking_uri, method, params, out, files)
    first = dict(outs[0])
    if len(outs) > 1:
        first["protocols"] = outs
    return first


@flow(name="hgc-clearing")
def clearing_flow(cfg: Config, data_dir: str = "data", method: str = "hgc", checkpoint: str | None = None,
                  seed: int = 0, tracking_uri: str = DEFAULT_TRACKING_URI) -> dict:
    cfg = with_served(cfg)  # a served run's --param cfg=... on top of the served config
    location = storage.pulled(data_dir, OBJECTS_DIR)  # a remote data_dir: work on its local mirror
    out = clearing_task(cfg, str(location.local), method, checkpoint, seed)
    params = {"method": method, "checkpoint": checkpoint or "shipped", "seed": seed, "data.dir": data_dir,
              "mode": "clearing", "evaluate": cfg.to_dict()["evaluate"]}
    out["mlflow_run_id"] = _track(tracking_uri, method, params, out, [])
    return out


def _rate(x) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def _num(x, fmt: str = ".2f") -> str:
    return "-" if x is None else format(x, fmt)


def _ci(out: dict, key: str) -> str:
    lo, hi = out.get(f"{key}_ci95") or (None, None)
    return "" if lo is None else f" [{100 * lo:.1f}, {100 * hi:.1f}]"


def table(out: dict) -> str:
    """The evaluation's figures as text: one summary line, a row per type, the outcomes."""
    protocol = protocol_name(out.get("mode", "approach"), out.get("friction"))
    lines = [f"method {out['method']} ({protocol}): SR {_rate(out['success_rate'])}"
             f"{_ci(out, 'success_rate')}  CR {_rate(out['completion_rate'])}{_ci(out, 'completion_rate')}  "
             f"({out['attempts']} attempts, {out['objects']} view-objects, "
             f"{out['views']} views, {out['scenes']} scenes, {out['time_per_view_s']:.3f} s per view to propose)",
             f"  interpenetration {_num(out['interpenetration_cm3'])} cm3, penetration at the stall "
             f"{_num(out['penetration_mm'])} mm (max {_num(out['max_penetration_mm'])}), epsilon "
             f"{_num(out['epsilon'], '.3f')}, force closure {_rate(out['force_closure_rate'])} "
             f"of {out['closed']} closed",
             f"  {'type':<20} {'attempts':>8} {'SR':>7} {'interpen.':>9} {'pen. mm':>8} {'epsilon':>8}"]
    for name, row in out["per_type"].items():
        lines.append(f"  {name:<20} {row['attempts']:>8} {_rate(row['success_rate']):>7} "
                     f"{_num(row['interpenetration_cm3']):>9} {_num(row['penetration_mm']):>8} "
                     f"{_num(row['epsilon'], '.3f'):>8}")
    lines.append("  outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(out["outcomes"].items())))
    seg = out.get("segmentation")
    if seg:
        lines.append(f"  clusters (evaluate.segmentation): {seg['clusters']} for {seg['objects']} seen view-objects; "
                     f"exact {seg['exact']}, merged {seg['merged']}, split {seg['split']}, missed {seg['missed']}")
    return "\n".join(lines)


def clearing_table(out: dict) -> str:
    lines = [f"clearing, method {out['method']}:",
             f"  {'layout':<11} {'objects':>7} {'scenes':>6} {'attempts':>8} {'SR':>7} {'cleared':>8}"]
    for row in out["rows"]:
        lines.append(f"  {row['layout']:<11} {row['objects_per_scene']:>7} {row['scenes']:>6} {row['attempts']:>8} "
                     f"{_rate(row['success_rate']):>7} {_rate(row['clearing_rate']):>8}")
    return "\n".join(lines)


def main(args: StageArgs) -> None:
    x = args.extra
    cfg = args.config
    protocols = protocols_of(cfg, x.mode, x.friction)
    if x.clearing and len(protocols) > 1:
        raise ValueError("--clearing runs one protocol: give one --mode and at most one --friction")
    cfg = cfg.replace(evaluate=cfg.evaluate.replace(mode=protocols[0][0], friction=protocols[0][1]))
    if x.objects_dir and not Path(x.objects_dir).is_dir():
        raise FileNotFoundError(f"--objects-dir {x.objects_dir}: not a folder of meshes (.obj/.stl/.ply)")
    storage.pulled(args.data_url, *READS)  # a remote --data-dir: into its mirror, for the checks below
    if x.objects_dir is None and x.seed is None and not x.clearing:
        # fail before the flow when there is nothing to evaluate
        evaluation_views(str(args.data_dir), scene_count(cfg, x.scenes))
    checkpoint = local_checkpoint(x.checkpoint, args.tracking_uri)
    # evaluate.evaluator_checkpoint: the same conventions
    cfg = cfg.replace(evaluate=cfg.evaluate.replace(
        evaluator_checkpoint=local_checkpoint(cfg.evaluate.evaluator_checkpoint, args.tracking_uri)))
    if x.clearing:
        seed = cfg.run.seed if x.seed is None else x.seed
        out = clearing_flow(cfg, args.data_url, x.method, checkpoint, seed, args.tracking_uri)
        print(clearing_table(out))
    else:
        export = str(Path(x.out).with_suffix(".npz")) if x.out else None
        pictures = str(Path(x.out).with_name(f"{Path(x.out).stem}-pictures")) if x.out else None
        out = evaluate_flow(cfg, args.data_url, x.method, checkpoint, x.scenes, x.seed, x.objects_dir, export,
                            args.tracking_uri, pictures, protocols)
        for one in out.get("protocols", [out]):
            print(table(one))
    if x.out:
        write_results(out, x.out)
        print(f"results: {x.out}" + (f", grasps: {out['grasps_file']}" if out.get("grasps_file") else ""))


def build_parser():
    p = make_parser("flows.evaluate", "Evaluate grasps in MuJoCo on test scenes (Prefect flow, MLflow run).")
    p.add_argument("--checkpoint", default=None, help="checkpoint path or models:/NAME/VERSION (default: shipped)")
    p.add_argument("--method", default="hgc", choices=METHODS)
    p.add_argument("--scenes", type=int, default=None,
                   help="evaluate on N scenes (default: evaluate.scenes; 0 = all stored)")
    p.add_argument("--seed", type=int, default=None,
                   help="build new test scenes from this seed (default: the stored test split)")
    p.add_argument("--objects-dir", default=None, help="a folder of user meshes (.obj/.stl/.ply) to build scenes of")
    p.add_argument("--mode", default=None,
                   help="protocol(s), comma-separated: approach (default, ours), placed (the paper's looser "
                        "mode), dexgraspbench (its triple and force test) (evaluate.mode)")
    p.add_argument("--friction", default=None,
                   help="sliding friction of hand and objects, comma-separated for a sweep, e.g. 0.3,0.5,0.7,1.0 "
                        "(evaluate.friction; default: as built, 1.0, or the protocol's)")
    p.add_argument("--clearing", action="store_true",
                   help="the sequential clearing mode (evaluate.clearing_*) instead of the per-view protocol")
    p.add_argument("--out", default=None, help="write the results as JSON here (grasp triples beside it, .npz)")
    return p


if __name__ == "__main__":
    raise SystemExit(run_main(main, build_parser()))
