"""Grasp-trial throughput: trials/s per core, raw mj_step rate, Python overhead, scaling.

    python benchmarks/grasp_trials.py [--family cylinder] [--trials 300] [--config conf/default.yaml]

Figures:
- trials_per_s_per_core: one thread running the trial protocol on real candidates.
- raw_step_rate: steps/s of mj_step itself during those same trials (time inside mj_step
  only), and held_step_rate: mj_step in a closed grasp with no Python in the loop.
- step_ratio = (mean steps per trial x trials/s) / raw_step_rate: the share of wall time
  spent in MuJoCo (1.0 = no Python overhead).
- scaling_2_workers: trials/s with 2 threads / with 1 thread (mj_step releases the GIL).
- peak_rss_mb: peak resident memory of this process (all workers are threads in it).
Ends with one line of JSON.
"""

from __future__ import annotations

import argparse
import json
import resource
import time

import mujoco
import numpy as np

from hgc.config import load_config
from hgc.grasps.synthesis import make_world, plan_trials
from hgc.hand import load_hand
from hgc.objects import build_object, plan_library


class StepTimer:
    """Wraps mujoco.mj_step to count steps and the time spent inside it."""

    def __init__(self) -> None:
        self.inner = mujoco.mj_step
        self.seconds = 0.0
        self.steps = 0

    def __call__(self, m, d, nstep=1):
        t = time.perf_counter()
        self.inner(m, d, nstep=nstep)
        self.seconds += time.perf_counter() - t
        self.steps += nstep


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default="conf/default.yaml")
    p.add_argument("--family", default="cylinder")
    p.add_argument("--trials", type=int, default=300)
    args = p.parse_args()
    cfg = load_config(args.config)
    hand = load_hand(cfg.hand.name)
    spec = next(s for s in plan_library(cfg, cfg.run.seed) if s.family == args.family)
    record = build_object(spec, cfg)
    plan = plan_trials(hand, record, cfg.grasps, cfg.run.seed)
    rng = np.random.default_rng(0)
    pick = np.sort(rng.choice(len(plan.candidates), size=min(args.trials, len(plan.candidates)), replace=False))
    cands = plan.candidates.select(pick)
    poses, types = cands.palm_poses(), cands.type
    world = make_world(hand, record)
    print(f"object {record.object_id}: {record.num_parts} convex parts, {len(cands)} trials")

    # 1 thread, with mj_step timed.
    timer = StepTimer()
    mujoco.mj_step = timer
    try:
        t0 = time.perf_counter()
        results = world.run_many(poses, types, threads=1)
        wall1 = time.perf_counter() - t0
    finally:
        mujoco.mj_step = timer.inner
    steps = np.array([r.steps for r in results])
    rate1 = len(results) / wall1
    raw = timer.steps / timer.seconds
    ratio = steps.mean() * rate1 / raw

    # Held-grasp stepping with no Python in the loop.
    held = [i for i, r in enumerate(results) if r.success][:5]
    d = mujoco.MjData(world.model)
    held_rates = []
    for i in held:
        world.run(d, poses[i], int(types[i]))
        t0 = time.perf_counter()
        mujoco.mj_step(world.model, d, nstep=1000)
        held_rates.append(1000 / (time.perf_counter() - t0))

    # 2 threads.
    t0 = time.perf_counter()
    world.run_many(poses, types, threads=2)
    rate2 = len(results) / (time.perf_counter() - t0)

    figures = {
        "trials_per_s_per_core": round(rate1, 1),
        "mean_steps_per_trial": round(float(steps.mean()), 1),
        "raw_step_rate": round(raw),
        "held_step_rate": round(float(np.mean(held_rates))) if held_rates else None,
        "step_ratio": round(float(ratio), 3),
        "trials_per_s_2_workers": round(rate2, 1),
        "scaling_2_workers": round(rate2 / rate1, 2),
        "success_rate": round(float(np.mean([r.success for r in results])), 3),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
    }
    for k, v in figures.items():
        print(f"{k:>24}: {v}")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
