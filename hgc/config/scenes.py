"""The scenes section: drops, cameras, views and labels of the cluttered scenes.

Every setting carries its meaning and range (``hgc settings scenes`` prints them).
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section


class ScenesConfig(_Section):
    """Cluttered scenes: drop, depth views, point-wise labels (paper, section IV-B)."""

    # how many, and where the stored shards are cut
    train_scenes: int = Field(40, ge=0, description="scenes dropped from the train split of the object library")
    test_scenes: int = Field(10, ge=0, description="scenes from the test (novel) split, for the evaluation")
    scenes_per_batch: int = Field(5, ge=1, description="scenes per task and per stored shard (the unit lost if a "
                                  "run is killed)")

    # the drop (hgc.sim.drop)
    objects_per_scene: int = Field(10, ge=1, le=30, description="objects dropped into each scene")
    layout: Literal["dense", "structured"] = Field(
        "dense", description="how the objects lie: dense (dropped into a walled bin of side pile_extent: a "
        "touching pile, objects leaning on and occluding each other) or structured (each settled alone, then "
        "moved apart over a square of side spread_extent)")
    table_half_extent: float = Field(0.4, gt=0.1, description="m, half side of the square table top")
    pile_extent: float = Field(
        0.3, description="m, side of the square the dense layout piles objects in (walls while dropping); at least "
        "0.05 and at most 2 * (table_half_extent - region_jitter)")
    spread_extent: float = Field(
        0.45, description="m, side of the square the structured layout spreads objects over; at least 0.05 and at "
        "most 2 * (table_half_extent - region_jitter)")
    region_jitter: float = Field(0.0, ge=0.0, description="m, the objects' region centre is drawn uniformly within "
                                 "+-this of the table centre in x and y")
    crop_extent: float = Field(
        0.45, gt=0.0, description="m, largest side of the views' crop square around the region centre (paper: the "
        "robot sees 45 x 45 cm); by default dense crops 35 cm, structured 45 cm")
    crop_margin: float = Field(0.025, ge=0.0, description="m, how far the views' crop reaches beyond the region's "
                               "edge on each side, up to crop_extent (a large value: always crop_extent)")
    drop_height: tuple[float, float] = Field(
        (0.1, 0.35), description="m above the table, [low, high] with 0 < low < high: each dense-layout object "
        "starts at least a height drawn uniformly in it (stacked so that bounding spheres do not overlap)")
    max_settle_time: float = Field(8.0, gt=0.0, description="s of simulated time (all phases of a drop) before a "
                                   "draw counts as not settled")
    settle_speed: float = Field(
        0.05, gt=0.0, description="m/s and rad/s: a draw is at rest when every object's mean linear and angular "
        "speeds over each 50 ms check stay below it for 0.2 s")
    max_resamples: int = Field(5, description="new draws for a scene that leaves the table, goes unstable or does "
                               "not settle, before the scene fails")

    # the cameras and depth images (hgc.sim.camera, hgc.labels.views)
    num_views: int = Field(4, ge=1, description="depth views rendered per scene")
    width: int = Field(640, ge=16, description="px, depth image width")
    height: int = Field(480, ge=16, description="px, depth image height")
    fovy: float = Field(45.0, gt=1.0, lt=150.0, description="deg, the camera's vertical field of view")
    camera_distance: tuple[float, float] = Field(
        (0.7, 1.0), description="m from the look-at point (the region centre), [near, far] with 0 < near <= far: "
        "each view's drawn uniformly in it")
    camera_elevation: tuple[float, float] = Field(
        (35.0, 75.0), description="deg above the table plane, [low, high] within (0, 90]: each view's drawn "
        "uniformly in it, the azimuth over the full circle")
    depth_noise: float = Field(0.001, ge=0.0, description="m, std of Gaussian depth noise with sensor gaussian "
                               "(0 = exact depth)")
    sensor: Literal["gaussian", "structured_light"] = Field(
        "gaussian", description="how the depth images are corrupted: gaussian (depth_noise everywhere) or "
        "structured_light (a real sensor's: noise growing with distance, shadows and flying pixels at edges, holes "
        "on dark objects; hgc.sim.sensor_noise, where the figures and their sources are)")
    depth_filter: Literal["none", "edges"] = Field(
        "none", description="the depth pre-processing a robot runs before it makes a cloud, in the views and in "
        "hgc predict: none, or edges (every pixel on a depth edge dropped, so the flying pixels go; "
        "hgc.perception.depth_cloud.drop_edge_pixels)")
    renderer: Literal["auto", "gl", "raycast"] = Field(
        "auto", description="how depth is rendered: gl (MuJoCo's offscreen OpenGL), raycast (one ray per pixel, no "
        "GL) or auto (OpenGL if it works, else ray casting, with one warning)")
    points_per_view: int = Field(20000, ge=1, description="points sampled from each view's cropped cloud (repeated "
                                 "where it has fewer)")
    workspace: float = Field(0.5, gt=0.0, description="m, half side of the crop cube around the table centre "
                             "(paper: 1 m cube)")

    # the labels (hgc.labels)
    label_radius: float = Field(0.005, gt=0.0, description="m, KD-tree radius within which a grasp's label is "
                                "broadcast to cloud points (paper: 5 mm)")
    table_negative_rate: float = Field(0.05, ge=0.0, le=1.0, description="share of table points sampled as "
                                       "labelled negatives (paper: 0.05)")
    trials_per_object: int = Field(80, ge=1, description="grasp executions per scene object that make its labels, "
                                   "shared evenly over grasp types (hgc.labels.scene_grasps)")
    max_approach_tilt: float = Field(90.0, gt=0.0, le=90.0, description="deg from straight down: steepest approach "
                                     "of new in-scene candidates (90: side grasps of standing objects included)")
    robustness_trials: int = Field(
        0, ge=0, le=32, description="perturbed re-executions of every verified label (hgc.labels.robustness), its "
        "score the share of its executions that lifted; 0 = none (score = its one execution's lift)")
    execution: Literal["fast", "reference"] = Field(
        "fast", description="how cheaply each label execution is simulated (hgc.sim.execution_settings): fast (the "
        "close ends at a looser stall, the lift once its outcome is decided) or reference (every phase to its end; "
        "benchmarks/scene_executions.py measures both on the same executions)")
    arm: Literal["smooth", "staircase"] = Field(
        "smooth", description="how the hand squeezes and the arm lifts in each label execution (hgc.sim.arm): "
        "smooth (the squeeze settled at the force limit, then a minimum-jerk rise, what a real arm runs) or "
        "staircase (0.15 rad past the stall, the wrist target stepped every 20 ms: the labels before smooth); "
        "evaluate.mode approach runs smooth, approach_staircase the other")

    def num_scenes(self, split: str) -> int:
        """Scenes of ``split`` ("train" or "test")."""
        return self.train_scenes if split == "train" else self.test_scenes

    def num_batches(self, split: str) -> int:
        """Stored batches of ``split``: its scenes cut into groups of ``scenes_per_batch``."""
        return -(-self.num_scenes(split) // self.scenes_per_batch)

    @model_validator(mode="after")
    def _check(self) -> Self:
        for key in ("pile_extent", "spread_extent"):
            _require(0.05 <= getattr(self, key) <= 2 * (self.table_half_extent - self.region_jitter),
                     f"scenes.{key}", "must be >= 0.05 m and fit on the table: <= 2 * (scenes.table_half_extent - "
                     "scenes.region_jitter)")
        _require(0 < self.drop_height[0] < self.drop_height[1], "scenes.drop_height",
                 "must be [low, high] with 0 < low < high")
        _require(0 < self.camera_distance[0] <= self.camera_distance[1], "scenes.camera_distance",
                 "must be [near, far] with 0 < near <= far")
        _require(0 < self.camera_elevation[0] <= self.camera_elevation[1] <= 90, "scenes.camera_elevation",
                 "must be [low, high] degrees within (0, 90]")
        return self
