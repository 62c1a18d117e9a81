"""hgc: dexterous five-finger grasping in clutter (HGC-Net pipeline).

Subpackages follow the pipeline: ``hand`` -> ``objects`` -> ``sim`` / ``grasps`` ->
``labels`` -> ``model`` -> ``train`` / ``eval``; ``io`` owns every on-disk store.
"""

import os

# Headless rendering by default; MuJoCo reads this once, at its first import.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
