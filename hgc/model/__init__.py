"""HGC-Net model: PointNet++ backbone layers, heads, losses and the predictor."""
