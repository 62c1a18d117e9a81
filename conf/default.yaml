# Default scale for a 2-core laptop-class machine: the whole pipeline in under an hour.
# Every key is documented in hgc/config.py; override any with --set section.key=value.
run:
  seed: 0
  workers: 2
hand:
  name: hit_dlr2
objects:
  num_objects: 36          # 14 families round-robin, 2-3 objects each
  families: [box, cylinder, bottle, mug, bowl, ball, ellipsoid, capsule, torus, cone, tool, banana, superquadric, blob]
  test_fraction: 0.2       # per family, held out as novel objects
  min_extent: 0.03
  max_extent: 0.25
  density: 500.0
  decomposition: vhacd     # used for imported meshes and families without exact parts
  max_convex_parts: 12
  max_hull_vertices: 128    # per part: keeps contacts cheap for round objects
  import_dirs: []
  import_units: auto
  import_split: auto
grasps:
  points_per_object: 256   # evenly spaced surface points (paper: 512)
  depths: [0.015, 0.03, 0.045]
  angles: 6
  types: [0, 1, 2, 3, 4]
  max_trials_per_object: 3000   # of ~23k candidates, after the FCL pre-filter
  trials_per_chunk: 500
