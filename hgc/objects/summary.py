"""A plain-text summary table of a library build (objects per family and split)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def summary_table(metas: Iterable[dict[str, Any]], built: int, skipped: int, seconds: float) -> str:
    """Rows per family: train/test counts, mass range (kg), mean parts; then totals.

    Args:
        metas: the meta.json content of every object in the library.
        built, skipped: how many objects this run built and found already built.
        seconds: wall time of the run.
    """
    metas = list(metas)
    fams: dict[str, list[dict[str, Any]]] = {}
    for m in metas:
        fams.setdefault(m["family"], []).append(m)
    head = f"{'family':<14}{'train':>6}{'test':>6}{'mass kg (min-max)':>22}{'parts':>7}"
    lines = [head, "-" * len(head)]
    for fam in sorted(fams):
        ms = fams[fam]
        train = sum(m["split"] == "train" for m in ms)
        masses = [m["mass"] for m in ms]
        parts = sum(m["num_parts"] for m in ms) / len(ms)
        lines.append(f"{fam:<14}{train:>6}{len(ms) - train:>6}"
                     f"{f'{min(masses):.3f}-{max(masses):.3f}':>22}{parts:>7.1f}")
    lines.append("-" * len(head))
    train = sum(m["split"] == "train" for m in metas)
    masses = [m["mass"] for m in metas] or [0.0]
    lines.append(f"{'total':<14}{train:>6}{len(metas) - train:>6}{f'{min(masses):.3f}-{max(masses):.3f}':>22}")
    lines.append(f"built {built}, skipped {skipped} (already built), {seconds:.1f} s")
    return "\n".join(lines)
