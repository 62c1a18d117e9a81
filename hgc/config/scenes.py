"""The scenes section: drops, cameras, views and labels of the cluttered scenes."""

from __future__ import annotations

from typing import Literal, Self

from pydantic import model_validator

from hgc.config.base import _require, _Section


class ScenesConfig(_Section):
    """Cluttered scenes: drop, depth views, point-wise labels (paper, section IV-B)."""

    train_scenes: int = 40  # scenes from the train split of the library
    test_scenes: int = 10  # scenes from the test (novel) split, for evaluation
    scenes_per_batch: int = 5  # scenes per task and per stored shard (the unit lost if killed)
    objects_per_scene: int = 10
    layout: Literal["dense", "structured"] = "dense"  # a touching pile, or objects resting apart
    table_half_extent: float = 0.4  # m, half side of the square table top
    # The objects' region: a square on the table around the region centre (hgc/sim/drop.py).
    pile_extent: float = 0.3  # m, side of the square the dense layout piles objects in (walls while dropping)
    spread_extent: float = 0.45  # m, side of the square the structured layout spreads objects over
    region_jitter: float = 0.0  # m, region centre drawn uniformly within +-this of the table centre in x and y
    # Views are cropped (x, y) to the layout's region grown by crop_margin on each side, at most
    # crop_extent wide (paper: the robot sees 45 x 45 cm): dense 35 cm, structured 45 cm by default.
    crop_extent: float = 0.45  # m, largest side of the crop square around the region centre
    crop_margin: float = 0.025  # m beyond the region's edge (a large value: always crop_extent)
    drop_height: tuple[float, float] = (0.1, 0.35)  # m above the table, dense layout
    max_settle_time: float = 8.0  # simulated s (all phases of a drop) before a draw counts as not settled
    # m/s and rad/s: every object's mean speeds over each 50 ms check below both for 0.2 s = at rest
    settle_speed: float = 0.05
    max_resamples: int = 5  # new draws for a scene that leaves the table or does not settle
    num_views: int = 4
    width: int = 640  # px
    height: int = 480  # px
    fovy: float = 45.0  # deg, vertical field of view
    camera_distance: tuple[float, float] = (0.7, 1.0)  # m from the look-at point (the region centre)
    camera_elevation: tuple[float, float] = (35.0, 75.0)  # deg above the table plane
    depth_noise: float = 0.001  # m, std of Gaussian depth noise (0 = exact depth), with sensor gaussian
    # How the depth images are corrupted: gaussian (depth_noise everywhere) or structured_light (a real
    # sensor's: noise growing with distance, shadows and flying pixels at edges, dark objects' holes;
    # hgc.sim.sensor_noise, where the figures and their sources are).
    sensor: Literal["gaussian", "structured_light"] = "gaussian"
    # The depth pre-processing a robot runs before it makes a cloud, in the views and in hgc predict:
    # none, or edges (every pixel on a depth edge dropped: the flying pixels go;
    # hgc.geometry.depth_cloud.drop_edge_pixels).
    depth_filter: Literal["none", "edges"] = "none"
    renderer: Literal["auto", "gl", "raycast"] = "auto"  # auto: OpenGL if it works, else ray casting
    points_per_view: int = 20000
    workspace: float = 0.5  # m, half side of the crop cube around the table centre (paper: 1 m cube)
    label_radius: float = 0.005  # m, KD-tree radius for broadcasting labels (paper: 5 mm)
    table_negative_rate: float = 0.05  # share of table points sampled as labelled negatives (paper: 0.05)
    # Labels come from grasps executed in each settled scene (hgc.labels.scene_grasps):
    trials_per_object: int = 80  # executions per scene object, shared evenly over grasp types
    max_approach_tilt: float = 90.0  # deg from straight down: steepest approach of new in-scene candidates
    # Perturbed re-executions of every verified label (hgc.labels.robustness): its score becomes
    # the share of its executions that lifted. 0 = none (score = the lift share of its one execution).
    robustness_trials: int = 0
    # How cheaply each label execution is simulated (hgc.sim.execution_settings): fast ends the
    # close at a looser stall and the lift once its outcome is decided; reference runs every
    # phase to its end (benchmarks/scene_executions.py measures both on the same executions).
    execution: Literal["fast", "reference"] = "fast"
    # How the hand squeezes and the arm lifts in each label execution (hgc.sim.arm): smooth (the
    # squeeze settled at the force limit, then a minimum-jerk rise: what a real arm runs) or
    # staircase (0.15 rad past the stall, the wrist target stepped every 20 ms: labels before it).
    # The evaluation's approach mode runs smooth, approach_staircase the other.
    arm: Literal["smooth", "staircase"] = "smooth"

    def num_scenes(self, split: str) -> int:
        """Scenes of ``split`` ("train" or "test")."""
        return self.train_scenes if split == "train" else self.test_scenes

    def num_batches(self, split: str) -> int:
        """Stored batches of ``split``: its scenes cut into groups of ``scenes_per_batch``."""
        return -(-self.num_scenes(split) // self.scenes_per_batch)

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.train_scenes >= 0, "scenes.train_scenes", "must be >= 0")
        _require(self.test_scenes >= 0, "scenes.test_scenes", "must be >= 0")
        _require(self.scenes_per_batch >= 1, "scenes.scenes_per_batch", "must be >= 1")
        _require(1 <= self.objects_per_scene <= 30, "scenes.objects_per_scene", "must be in [1, 30]")
        _require(self.table_half_extent > 0.1, "scenes.table_half_extent", "must be > 0.1 m")
        for key in ("pile_extent", "spread_extent"):
            _require(0.05 <= getattr(self, key) <= 2 * (self.table_half_extent - self.region_jitter),
                     f"scenes.{key}", "must be >= 0.05 m and fit on the table: <= 2 * (scenes.table_half_extent - "
                     "scenes.region_jitter)")
        _require(self.region_jitter >= 0, "scenes.region_jitter", "must be >= 0")
        _require(self.crop_extent > 0, "scenes.crop_extent", "must be > 0")
        _require(self.crop_margin >= 0, "scenes.crop_margin", "must be >= 0")
        _require(0 < self.drop_height[0] < self.drop_height[1], "scenes.drop_height",
                 "must be [low, high] with 0 < low < high")
        _require(self.max_settle_time > 0, "scenes.max_settle_time", "must be > 0")
        _require(self.settle_speed > 0, "scenes.settle_speed", "must be > 0")
        _require(self.num_views >= 1, "scenes.num_views", "must be >= 1")
        _require(self.width >= 16 and self.height >= 16, "scenes.width", "image must be at least 16x16 px")
        _require(1.0 < self.fovy < 150.0, "scenes.fovy", "must be in (1, 150) degrees")
        _require(0 < self.camera_distance[0] <= self.camera_distance[1], "scenes.camera_distance",
                 "must be [near, far] with 0 < near <= far")
        _require(0 < self.camera_elevation[0] <= self.camera_elevation[1] <= 90, "scenes.camera_elevation",
                 "must be [low, high] degrees within (0, 90]")
        _require(self.depth_noise >= 0, "scenes.depth_noise", "must be >= 0")
        _require(self.points_per_view >= 1, "scenes.points_per_view", "must be >= 1")
        _require(self.workspace > 0, "scenes.workspace", "must be > 0")
        _require(self.label_radius > 0, "scenes.label_radius", "must be > 0")
        _require(0 <= self.table_negative_rate <= 1, "scenes.table_negative_rate", "must be in [0, 1]")
        _require(self.trials_per_object >= 1, "scenes.trials_per_object", "must be >= 1")
        _require(0 < self.max_approach_tilt <= 90, "scenes.max_approach_tilt", "must be in (0, 90] degrees")
        _require(0 <= self.robustness_trials <= 32, "scenes.robustness_trials", "must be in [0, 32]")
        return self
