"""hgc: dexterous five-finger grasping in clutter (HGC-Net pipeline).

Subpackages follow the pipeline: ``hand`` -> ``objects`` -> ``sim`` / ``grasps`` ->
``labels`` -> ``model`` -> ``train`` / ``eval``; ``io`` owns every on-disk store.
"""

__version__ = "0.1.0"
