"""The evaluate section: the benchmark in MuJoCo (``hgc.eval``, ``python -m flows.evaluate``).

The scenes, the protocol and its friction, where the objects a method sees come from, the
baselines' budgets, the clearing mode and the outputs. What a method does on a view is elsewhere:
the grasp selection it shares with ``hgc predict`` is the ``selection`` section, how objects
are found in a cloud alone the ``segmentation`` section. Every setting carries its meaning and
range (``hgc settings evaluate`` prints them); the figures behind the defaults are in
docs/evaluation.md and docs/results.md.
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section


class EvaluateConfig(_Section):
    """The evaluation in MuJoCo (``hgc.eval``, ``python -m flows.evaluate``): which test scenes,
    which protocol executes the grasps, where the objects come from, the baselines and the
    outputs. The grasps of HGC-Net are chosen by the ``selection`` section."""

    # the benchmark
    scenes: int = Field(5, ge=0, description="test scenes evaluated without --scenes (0 = every stored one)")
    mode: Literal["approach", "approach_staircase", "placed", "paper_sim", "dexgraspbench"] = Field(
        "approach", description="the protocol (hgc.eval.physics): approach (ours: guarded approach, close, the squeeze "
        "settled at the force limit, a minimum-jerk lift), approach_staircase (the same with the execution before the "
        "smooth arm: 0.15 rad squeeze with the lift, the wrist stepped every 20 ms), placed (the paper's looser mode: "
        "no approach, closed toward the final preset + 0.2 rad), paper_sim (placed with the paper's public simulator's "
        "finger servos and viscosity, any object lifted counts: calibration only), dexgraspbench (its pre-grasp / "
        "grasp / squeeze triple, 0.1 kg objects, friction 0.6, forces from 6 directions)")
    friction: float | None = Field(
        None, gt=0, description="sliding friction of the hand's and the objects' geoms (the hand's decides every hand "
        "contact); null: as built (1.0), or the protocol's (dexgraspbench: 0.6)")

    # what makes an object: the benchmark's choice (how clusters are found: the segmentation section)
    segmentation: Literal["simulator", "clusters"] = Field(
        "simulator", description="the points of an object for the per-object choice, the sweep check and the "
        "evaluator: simulator (the views' stored segmentation) or clusters (from the cloud alone: the table plane by "
        "RANSAC, then DBSCAN), as a robot must")

    # baselines and other protocols
    graspit_proposals: int = Field(360, ge=1, description="grasps the GraspIt!-style planner proposes per scene "
                                   "(paper: 360)")
    graspit_steps: int = Field(200, ge=1, description="simulated-annealing steps per proposal's chain (GraspIt!: "
                               "75K; ~90 ms per step of all 360 chains on one core)")
    clearing_scenes: int = Field(2, ge=1, description="scenes per (layout, object count) of the clearing mode")
    clearing_counts: tuple[int, ...] = Field((4, 8, 12), min_length=1, description="objects per clearing scene "
                                             "(the paper's real-robot rows)")

    # outputs
    pictures: int = Field(1, ge=0, description="views whose executed grasps are drawn (PNG, GLB, PLY) and logged to "
                          "the MLflow run, the first of the evaluated scenes")
    replays: bool = Field(True, description="GIFs of the first lifted and first dropped (or failed) attempt, logged "
                          "beside the pictures; any attempt: hgc replay RESULTS --attempt N")

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(min(self.clearing_counts) >= 1, "evaluate.clearing_counts", "must list object counts >= 1")
        return self
