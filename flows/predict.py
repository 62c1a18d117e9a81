"""Grasps from a robot's depth camera: a depth image, its intrinsics and the camera pose in, ranked grasps out.

    python -m flows.predict --depth D.png|D.npy --intrinsics fx,fy,cx,cy --camera-pose POSE.json
        [--depth-scale 0.001] [--checkpoint PATH|models:/NAME/VERSION] [--out predictions/] [--top 10]
        [--workspace-centre x,y] [--seed 0]
    python -m flows.predict --from-view test:0 [--data-dir data] [--out predictions/]

1. reads the depth (a 16-bit PNG in millimetres unless ``--depth-scale`` says otherwise,
   or a ``.npy``, metres by default) and the camera -> table pose (``hgc.io.camera_input``
   gives the conventions: table frame with the table top at z = 0, OpenCV camera axes);
2. back-projects it, crops to the table's workspace and the ``scenes.crop_extent`` square
   (45 x 45 cm) around ``--workspace-centre``, samples ``scenes.points_per_view`` points
   (``hgc.model.from_depth``: the data stages' own functions);
3. predicts (``GraspPredictor``; the shipped model unless ``--checkpoint``) and flags each
   grasp whose open hand at its pre-grasp would hold cloud points (``pregrasp_free``, the
   evaluation's cloud-only check);
4. prints the ``--top`` ranked grasps and writes into ``--out``: ``grasps.json`` (every
   grasp: score, type, palm position and quaternion in the table frame, joints),
   ``grasps.npz`` (the pre-grasp / grasp / squeeze triples of DexGraspBench's layout,
   ``hgc.eval.export``, wrist poses in the table frame) and ``grasps.png`` (the cloud with
   the best grasps drawn).

``--from-view SPLIT:INDEX`` first renders a stored view of ``--data-dir`` again from its
camera, noise-free (``hgc.labels.views.view_depth``), and writes what a robot's camera
would give there into ``--out``: ``depth.png`` (16-bit, mm), ``intrinsics.txt`` and
``camera_pose.json``; then predicts on those files, as a user's own would be.

The same as a Python call: :func:`predict_depth`; as a Prefect flow (and deployment
``hgc-predict`` of ``python -m flows.serve``): :func:`predict_flow`. The command line calls
the function directly: no Prefect server is needed to predict.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from prefect import flow

from flows.cli import StageArgs, make_parser, run_main
from flows.served import with_served
from hgc.config import Config

TEMPORARY_API = False  # the command line predicts without Prefect (predict_flow is for deployments)
TOP = 10  # grasps printed and drawn
OUT_DIR = "predictions"


def export_view(cfg: Config, data_dir: str | Path, split: str, index: int, out: str | Path) -> tuple[Path, str, Path]:
    """Render stored view ``index`` of ``split`` as a depth camera would see it; write ``depth.png``
    (uint16 mm), ``intrinsics.txt`` and ``camera_pose.json`` into ``out``; returns (depth, intrinsics, pose)."""
    from PIL import Image

    from hgc.io import SceneStore
    from hgc.io.camera_input import write_camera_pose
    from hgc.labels.views import view_depth
    from hgc.objects import ObjectLibrary

    store = SceneStore(data_dir, split)
    if not 0 <= index < store.num_views:
        raise ValueError(f"--from-view {split}:{index}: the {split} split of {data_dir} has {store.num_views} views")
    view = store.view(index)
    depth, intr = view_depth(view, ObjectLibrary(data_dir), cfg.scenes)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "depth.png"
    Image.fromarray(np.round(depth * 1000.0).astype(np.uint16)).save(png)
    intrinsics = f"{intr.fx:.6f},{intr.fy:.6f},{intr.cx:.6f},{intr.cy:.6f}"
    (out / "intrinsics.txt").write_text(intrinsics + "\n")
    return png, intrinsics, write_camera_pose(out / "camera_pose.json", view.camera_pose)


def _view(text: str) -> tuple[str, int]:
    split, _, index = text.partition(":")
    if split not in ("train", "test") or not index.isdigit():
        raise ValueError(f"--from-view {text}: give SPLIT:INDEX, e.g. test:0")
    return split, int(index)


def grasp_rows(grasps, type_names: list[str], free: np.ndarray, cloud: np.ndarray) -> list[dict]:
    """One JSON row per grasp, best first (``point``: the cloud point it was predicted at)."""
    return [{"rank": k + 1, "score": float(grasps.scores[k]), "type": int(grasps.types[k]),
             "type_name": type_names[int(grasps.types[k])], "point": cloud[int(grasps.point_indices[k])].tolist(),
             "position": grasps.positions[k].tolist(),
             "quaternion_wxyz": grasps.quaternions[k].tolist(), "joints": grasps.joints[k].tolist(),
             "pregrasp_free": bool(free[k]) if k < len(free) else None} for k in range(len(grasps))]


def predict_depth(cfg: Config, depth: str | Path, intrinsics: str, camera_pose: str | Path, out: str | Path = OUT_DIR,
                  depth_scale: float | None = None, checkpoint: str | None = None, top: int = TOP, seed: int = 0,
                  centre: tuple[float, float] = (0.0, 0.0)) -> dict:
    """Predict grasps for one depth image file and write them into ``out``; returns the JSON written.

    Args: intrinsics: "fx,fy,cx,cy" (px). camera_pose: a JSON file (``hgc.io.camera_input``).
        top: grasps checked, printed and drawn (all are written). centre: (2,) m, the crop's centre.
    """
    from flows.evaluate import write_results
    from hgc.eval.export import grasp_triples
    from hgc.eval.pictures import cloud_grasps_figure
    from hgc.grasps.cloud_check import pregrasp_free
    from hgc.hand import load_hand
    from hgc.io.camera_input import parse_intrinsics, read_camera_pose, read_depth
    from hgc.model import GraspPredictor
    from hgc.model.from_depth import predict_from_depth

    image = read_depth(depth, depth_scale)
    intr = parse_intrinsics(intrinsics, image.shape[1], image.shape[0])
    pose = read_camera_pose(camera_pose)
    predictor = GraspPredictor.from_checkpoint(checkpoint, device=cfg.train.device)
    grasps, cloud = predict_from_depth(predictor, image, intr, pose, cfg.scenes, seed, centre)
    hand = load_hand(cfg.hand.name)
    best = grasps.select(np.arange(min(top, len(grasps))))
    free = pregrasp_free(hand, best, cloud.astype(float), cfg.evaluate.pregrasp_clearance)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    k = len(grasps)
    triples = grasp_triples(hand, grasps.palm_poses(), grasps.joints, grasps.types,
                            np.broadcast_to(np.eye(4), (k, 4, 4))) if k else {}
    npz = out / "grasps.npz"
    np.savez_compressed(npz, **triples, type=grasps.types, score=grasps.scores,
                        joint_names=np.array(hand.joint_names, dtype=str))
    picture = cloud_grasps_figure(cloud, best, hand, out / "grasps.png", max_grasps=top, camera_pose=pose)
    result = {"depth": str(depth), "intrinsics": intrinsics, "camera_pose": str(camera_pose),
              "checkpoint": checkpoint or "shipped", "points": int(len(cloud)), "grasps_total": k,
              "frame": "table (camera_pose's target frame), m, quaternions w x y z", "triples": str(npz),
              "picture": str(picture), "grasps": grasp_rows(grasps, hand.type_names, free, cloud)}
    write_results(result, out / "grasps.json")
    return result


@flow(name="hgc-predict")
def predict_flow(cfg: Config, depth: str, intrinsics: str, camera_pose: str, out: str = OUT_DIR,
                 depth_scale: float | None = None, checkpoint: str | None = None, top: int = TOP,
                 seed: int = 0, centre: list[float] | None = None) -> dict:
    """:func:`predict_depth` as a Prefect flow (a deployment of ``flows.serve``)."""
    cfg = with_served(cfg)  # a served run's --param cfg=... on top of the served config
    return predict_depth(cfg, depth, intrinsics, camera_pose, out, depth_scale, checkpoint, top, seed,
                         tuple(centre) if centre else (0.0, 0.0))


def table(result: dict, top: int) -> str:
    rows = result["grasps"][:top]
    lines = [f"{result['grasps_total']} grasps from {result['points']} points; the best {len(rows)} "
             f"(table frame, m):",
             f"  {'rank':>4} {'score':>6} {'type':<20} {'x':>7} {'y':>7} {'z':>7}  pre-grasp free"]
    for r in rows:
        x, y, z = r["position"]
        lines.append(f"  {r['rank']:>4} {r['score']:>6.3f} {r['type_name']:<20} {x:>7.3f} {y:>7.3f} {z:>7.3f}  "
                     f"{'yes' if r['pregrasp_free'] else 'no'}")
    lines.append(f"written: {Path(result['picture']).parent}/grasps.json, grasps.npz, grasps.png")
    return "\n".join(lines)


def _centre(text: str | None) -> tuple[float, float]:
    if not text:
        return (0.0, 0.0)
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--workspace-centre {text}: give x,y in metres in the table frame, e.g. 0.1,-0.05") from None
    return (x, y)


def main(args: StageArgs) -> None:
    x = args.extra
    if x.top < 1:
        raise ValueError(f"--top {x.top}: must be >= 1")
    checkpoint = x.checkpoint
    if checkpoint and checkpoint.startswith(("models:/", "runs:/")):
        from hgc.tracking import download_model

        checkpoint = str(download_model(checkpoint, tempfile.mkdtemp(prefix="hgc-ckpt-"), args.tracking_uri))
    depth, intrinsics, pose = x.depth, x.intrinsics, x.camera_pose
    if x.from_view:
        depth, intrinsics, pose = export_view(args.config, args.data_dir, *_view(x.from_view), x.out)
        print(f"{x.from_view} of {args.data_dir} rendered as a depth camera sees it: {depth}, "
              f"--intrinsics {intrinsics}, {pose}")
    elif not (depth and intrinsics and pose):
        raise ValueError("give --depth, --intrinsics and --camera-pose (or --from-view SPLIT:INDEX)")
    result = predict_depth(args.config, depth, intrinsics, pose, x.out, x.depth_scale, checkpoint,
                           x.top, x.seed, _centre(x.workspace_centre))
    print(table(result, x.top))


def build_parser():
    p = make_parser("flows.predict", "Grasps from a depth image, its intrinsics and the camera pose.")
    p.add_argument("--depth", help="depth image: 16-bit .png (mm unless --depth-scale) or .npy (m)")
    p.add_argument("--intrinsics", help="fx,fy,cx,cy in pixels of the depth image")
    p.add_argument("--camera-pose",
                   help='JSON: {"camera_to_table": 4x4} or {"position": [..], "quaternion_wxyz": [..]} '
                        "(OpenCV camera axes; table frame: table top at z = 0, z up)")
    p.add_argument("--depth-scale", type=float, default=None,
                   help="metres per stored depth unit (default: 0.001 for PNG, 1 for .npy)")
    p.add_argument("--checkpoint", default=None, help="checkpoint path or models:/NAME/VERSION (default: shipped)")
    p.add_argument("--out", default=OUT_DIR, help=f"folder for grasps.json, grasps.npz, grasps.png (default {OUT_DIR})")
    p.add_argument("--top", type=int, default=TOP, help=f"grasps printed, checked and drawn (default {TOP})")
    p.add_argument("--workspace-centre", default=None, help="x,y (m, table frame) of the 45 x 45 cm crop (default 0,0)")
    p.add_argument("--seed", type=int, default=0, help="seed of the point sampling")
    p.add_argument("--from-view", default=None, metavar="SPLIT:INDEX",
                   help="render this stored view of --data-dir as depth files into --out, then predict on them")
    return p


if __name__ == "__main__":
    raise SystemExit(run_main(main, build_parser(), temporary_api=TEMPORARY_API))
