"""Perception: a camera's depth image -> the cloud in the table frame -> the objects on the table.

One road for the views the scenes stage renders and for a robot's real camera (``hgc predict``):

- ``depth_cloud``: the depth pre-processing (the edge filter), back-projection, the workspace
  crop and the network's fixed-size sample;
- ``table_frame``: the table plane found in the depth (RANSAC) and the frame on it;
- ``camera_cloud``: a camera input's cloud, the pose given or found, the workspace drawn;
- ``segmentation``: the table plane, the clusters on it (DBSCAN), long ones cut;
- ``objects``: the clusters that are objects on the table, and those left out (a robot's
  base, a wall, a piece floating over the table), listed.

Below the simulator and the selection: it needs only numpy, scipy and the pinhole model.
"""
