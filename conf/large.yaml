# A large data run for this machine (2 cores): household objects of real size and weight, aimed
# at 10x the default's in-scene executions; resumable. Made once here: 120,575 executions in
# 2 h 2 min (docs/scaling.md, "The large run").
#   hgc objects --config conf/large.yaml --data-dir data/large
#   hgc grasps  --config conf/large.yaml --data-dir data/large
#   hgc scenes  --config conf/large.yaml --data-dir data/large
#   python -m benchmarks.data_yield data/large --config conf/large.yaml
# The budget goes to executions, not views: the evaluator learns from every execution, a view
# costs a render and a label broadcast. Same on a Dask cluster: --set run.runner=dask.
run:
  seed: 0
  workers: 2
objects:
  num_objects: 182          # 14 families x 13
  test_fraction: 0.15       # 2 of 13 per family held out: 28 novel objects, 154 for training
  masses: household
grasps:
  points_per_object: 256
  max_trials_per_object: 150   # single-object trials: the store's proposals come first in each scene
  trials_per_chunk: 150
scenes:
  train_scenes: 350
  test_scenes: 20
  scenes_per_batch: 10
  objects_per_scene: 10
  layout: dense
  num_views: 2              # the executions teach; 2 views per scene label them
  trials_per_object: 120    # in-scene executions per object, at most (the FCL filter grants fewer in a pile)
  execution: fast
  arm: smooth
