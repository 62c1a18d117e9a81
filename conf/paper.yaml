# The paper's scale (Li et al., ICRA 2022, section IV): 179+ objects, 512 points each.
# Meant for a cluster: run it with --set run.runner=dask --set run.dask_address=tcp://HOST:8786
# (docs/scaling.md: ~210 core-hours of data, ~400 CPU core-hours of training).
run:
  seed: 0
  workers: 16
objects:
  num_objects: 182         # 14 families x 13 objects >= the paper's 179
  test_fraction: 0.2
  decomposition: coacd     # slower, tighter parts; a one-time cost per object
  max_convex_parts: 16
grasps:
  points_per_object: 512
  depths: [0.0, 0.01, 0.02, 0.03, 0.04, 0.05]
  angles: 8                # 512 x 6 x 8 x 5 = 122,880 candidates per object (paper: > 100k trials)
  types: [0, 1, 2, 3, 4]
  max_trials_per_object: 0
  trials_per_chunk: 2000
scenes:
  train_scenes: 5000       # paper: 5,000 scenes x 4 views = 20,000 views
  test_scenes: 100         # paper's evaluation: 100 scenes of 10 novel objects
  scenes_per_batch: 25
  objects_per_scene: 10
  num_views: 4
  points_per_view: 20000
model:
  grouping: msg            # the paper's multi-scale grouping
train:
  epochs: 80               # paper: Adam, lr 0.01 halved every 10 epochs, batch 32, 80 epochs
  val_scenes: 100
  batch_size: 32           # global: split over torchrun processes (one per GPU)
  num_points: 20000
  lr: 0.01
  lr_decay: 0.5
  lr_decay_every: 10
