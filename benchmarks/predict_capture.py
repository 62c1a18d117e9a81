"""Time to propose on a real 1280 x 720 capture: the cloud (table frame found from the depth, the
drawn workspace, the sample), the objects (clusters) and the selection (HGC-Net, cloud checks,
evaluator), warm (the models loaded once, as a robot's process keeps them).

    python -m benchmarks.predict_capture [--capture examples/captures/cleargrasp-real-123] [--repeats 3]
        [--set scenes.points_per_view=35000]

Prints each stage's median seconds and ends with one JSON line (``propose_s``: the three together).
"""

from __future__ import annotations

import statistics
from pathlib import Path

import torch

from benchmarks import common
from hgc.hand import load_hand
from hgc.io.camera_input import CameraInput
from hgc.selection.from_camera import grasps_from_camera
from hgc.selection.methods import evaluation_predictor, evaluation_scorer


def main() -> None:
    p = common.parser(__doc__, data_dir=None)
    p.add_argument("--capture", default="examples/captures/cleargrasp-real-123")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    cfg = common.config_of(a)
    d = Path(a.capture)
    camera = CameraInput(d / "depth.png", str(d / "intrinsics.json"),
                         workspace_mask=d / "workspace_mask.png" if (d / "workspace_mask.png").is_file() else None)
    predictor, scorer, hand = evaluation_predictor(None, cfg.selection), evaluation_scorer(cfg.selection), load_hand()
    times: dict[str, list[float]] = {"cloud": [], "objects": [], "selection": []}
    for r in range(a.repeats + 1):  # the first is the warm-up
        seen = grasps_from_camera(cfg, camera, predictor, scorer, hand)
        s = seen.seconds
        print(f"run {r}{' (warm-up)' if r == 0 else ''}: cloud {s['cloud']:.3f} s, objects {s['objects']:.3f} s, "
              f"selection {s['selection']:.3f} s, {len(seen.selection.passed)} grasps passed")
        if r:
            for key in times:
                times[key].append(s[key])
    depth = seen.depth
    med = {key: statistics.median(v) for key, v in times.items()}
    print(f"median: {', '.join(f'{key} {v:.3f} s' for key, v in med.items())}; propose {sum(med.values()):.3f} s")
    common.emit({"capture": str(d), "image": [int(depth.shape[1]), int(depth.shape[0])],
                 "points": int(cfg.scenes.points_per_view), **{f"{key}_s": round(v, 4) for key, v in med.items()},
                 "propose_s": round(sum(med.values()), 4), "threads": a.threads})


if __name__ == "__main__":
    main()
