"""The squeeze and lift of the same grasps under two arm motions, drawn: the palm's vertical
acceleration, the hand's grip on the object, and how far the object rose (``benchmarks/lift_profile.py``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

PERCENTILES = (25, 50, 75)  # the band and the line drawn per motion


def _band(rows: list[np.ndarray]) -> np.ndarray:
    """(3, T) 25th / 50th / 75th percentile over grasps of (T_i,) traces, each padded with its last value."""
    t = max(len(r) for r in rows)
    padded = np.stack([np.pad(r, (0, t - len(r)), mode="edge") for r in rows])
    return np.percentile(padded, PERCENTILES, axis=0)


def plot_lift_profiles(traces: dict[str, dict[str, list[np.ndarray]]], dt: float, path: str | Path,
                       title: str = "") -> Path:
    """Write a PNG of three panels (palm acceleration m/s^2, grip N, target rise mm) against time.

    Args:
        traces: motion name -> {"acceleration", "grip", "rise"} -> one (T_i,) array per grasp,
            sampled every physics step from the start of the squeeze.
        dt: s per sample.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("acceleration", "palm acceleration, vertical (m/s²)"), ("grip", "grip on the object (N)"),
              ("rise", "object rise (mm)"))
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 8), sharex=True)
    for (key, label), ax in zip(panels, axes, strict=True):
        for name, per in traces.items():
            if not per[key]:
                continue
            lo, mid, hi = _band(per[key])
            t = np.arange(len(mid)) * dt
            line, = ax.plot(t, mid, label=f"{name} (median of {len(per[key])})", lw=1.2)
            ax.fill_between(t, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time since the squeeze began (s)")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
