"""Several protocols (mode x friction) judging the same grasps: one grasp file, scored by each."""

from __future__ import annotations

from hgc.config import Config
from hgc.eval.physics import MODES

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
