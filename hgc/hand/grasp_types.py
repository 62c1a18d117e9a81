"""Grasp types: a named pair of joint presets (initial and final shape), read from YAML."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from hgc.hand.description import HandDescription

# The five grasp types of the paper (parallel extension, pen pinch, palmar pinch, precision
# sphere, medium wrap): every label array, store column and network head is sized by this.
NUM_TYPES = 5
LIMIT_TOLERANCE = 1e-4  # rad; presets are whole degrees, limits rounded to 4 decimals (5 deg = 0.08727)


@dataclass(frozen=True)
class GraspType:
    """One grasp type.

    index: position in the hand's ordered ``grasp_types`` (the ``type`` label 0-4).
    init, final: (J,) float radians in the hand's ``joint_names`` order.
    """

    name: str
    index: int
    init: np.ndarray
    final: np.ndarray


def load_grasp_types(path: Path, desc: HandDescription, fingers: tuple[str, ...]) -> OrderedDict[str, GraspType]:
    """Read the presets file; fail naming the file and entry on any problem."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: grasp-type presets of hand {desc.name!r} not found")
    data = yaml.safe_load(path.read_text()) or {}
    types = data.get("types")
    if not isinstance(types, dict) or not types:
        raise ValueError(f"{path}: expected a 'types' mapping of grasp types")
    lim = desc.joint_limits
    out: OrderedDict[str, GraspType] = OrderedDict()
    for k, (name, presets) in enumerate(types.items()):
        arrays = {}
        for which in ("init", "final"):
            entry = f"{path}: types.{name}.{which}"
            per_finger = (presets or {}).get(which)
            if not isinstance(per_finger, dict) or set(per_finger) != set(fingers):
                raise ValueError(f"{entry}: needs one list per finger: {', '.join(fingers)}")
            deg = []
            for f in fingers:
                vals = per_finger[f]
                if not (isinstance(vals, list) and len(vals) == 4):
                    raise ValueError(f"{entry}.{f}: needs 4 angles [ABD, IN, OUT, TIP] in degrees")
                if vals[3] != vals[2]:
                    raise ValueError(f"{entry}.{f}: TIP ({vals[3]}) must equal OUT ({vals[2]}), they are coupled 1:1")
                deg += vals
            rad = np.deg2rad(np.asarray(deg, dtype=float))
            bad = np.flatnonzero((rad < lim[:, 0] - LIMIT_TOLERANCE) | (rad > lim[:, 1] + LIMIT_TOLERANCE))
            if len(bad):
                j = bad[0]
                raise ValueError(f"{entry}: {desc.joint_names[j]} = {np.rad2deg(rad[j]):.1f} deg is outside the "
                                 f"joint limits [{np.rad2deg(lim[j, 0]):.1f}, {np.rad2deg(lim[j, 1]):.1f}] deg")
            arrays[which] = np.clip(rad, lim[:, 0], lim[:, 1])
            arrays[which].setflags(write=False)
        out[name] = GraspType(name=name, index=k, init=arrays["init"], final=arrays["final"])
    if len(types) != NUM_TYPES:
        raise ValueError(f"{path}: {len(types)} grasp types; the stores and the network hold exactly {NUM_TYPES} "
                         "(hgc.hand.grasp_types.NUM_TYPES)")
    return out
