"""The benchmark: scenes, the grasp file it scores, the protocols that execute it in MuJoCo, and the
figures. It never calls a model (the methods: ``hgc.selection``, ``hgc.baselines``)."""
