"""Training HGC-Net: samples from the scene store, the loop, validation metrics."""
