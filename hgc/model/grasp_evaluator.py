"""The grasp evaluator: P(lift | the cloud around a grasp, its type), a PointNet over the hand-frame crop.

HGC-Net regresses one pose per point; the evaluator judges a concrete pose. Its input is
what the open hand would sweep through and close on (``hgc.grasps.local_cloud``): the crop
of the observed cloud in the palm frame, each point flagged target / table, and per grasp
the type and gravity's direction in the palm frame. The network is PointNetGPD's shape: a
shared per-point MLP (the per-grasp features appended to every point, so each point is read
knowing the hand's type and how it hangs), max-pooled, then an MLP to one logit.

Trained on every in-scene execution of the training scenes (``hgc.train.evaluator_data``),
lifted = 1, every other outcome = 0 (``python -m flows.train_evaluator``).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from hgc.grasps.local_cloud import POINT_CHANNELS

PREDICT_BATCH = 512  # grasps per forward pass in probabilities()


class GraspEvaluator(nn.Module):
    """Logit of P(lift) per grasp.

    Args: global_channels: width of the per-grasp features (``grasp_globals``). width: the
        per-point MLP's widest layer. dropout: before the last layer, in training.
    """

    def __init__(self, global_channels: int, width: int = 256, dropout: float = 0.2):
        super().__init__()
        c = POINT_CHANNELS + global_channels
        self.global_channels, self.width = global_channels, width
        self.points = nn.Sequential(
            nn.Conv1d(c, 64, 1), nn.BatchNorm1d(64), nn.ReLU(),
            nn.Conv1d(64, 128, 1), nn.BatchNorm1d(128), nn.ReLU(),
            nn.Conv1d(128, width, 1), nn.BatchNorm1d(width), nn.ReLU(),
        )
        self.head = nn.Sequential(
            nn.Linear(width + global_channels, 128), nn.BatchNorm1d(128), nn.ReLU(), nn.Dropout(dropout),
            nn.Linear(128, 64), nn.ReLU(), nn.Linear(64, 1),
        )

    def forward(self, crops: torch.Tensor, globals_: torch.Tensor) -> torch.Tensor:
        """Args: crops: (B, M, POINT_CHANNELS) float. globals_: (B, global_channels) float.
        Returns: (B,) logits."""
        B, M, _ = crops.shape
        x = torch.cat([crops, globals_[:, None, :].expand(B, M, self.global_channels)], dim=2)
        feat = self.points(x.transpose(1, 2)).amax(dim=2)  # (B, width)
        return self.head(torch.cat([feat, globals_], dim=1))[:, 0]

    @torch.inference_mode()
    def probabilities(self, crops: np.ndarray, globals_: np.ndarray) -> np.ndarray:
        """(B,) float P(lift), in batches of ``PREDICT_BATCH``, on the model's device (put it in eval mode first).

        Args: crops: (B, M, POINT_CHANNELS). globals_: (B, global_channels). numpy, any float dtype.
        """
        device = next(self.parameters()).device
        out = [np.zeros(0)]
        for s in range(0, len(crops), PREDICT_BATCH):
            c = torch.from_numpy(np.asarray(crops[s:s + PREDICT_BATCH], dtype=np.float32)).to(device)
            g = torch.from_numpy(np.asarray(globals_[s:s + PREDICT_BATCH], dtype=np.float32)).to(device)
            out.append(torch.sigmoid(self(c, g)).double().cpu().numpy())
        return np.concatenate(out)
