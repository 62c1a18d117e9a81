# The shipped pair (hgc/model/shipped/): how each model the repo ships was made, on the default
# data (conf/default.yaml, seed 0, MuJoCo 4.1).
#   HGC-Net (hgc-net.pt): MLflow training run b8d8e138 (4.0.1 data, 20 epochs; docs/model.md),
#     python -m flows.train --config conf/default.yaml
#   the grasp evaluator (grasp-evaluator.pt, provenance in grasp-evaluator.json):
#     python -m flows.train_evaluator --config conf/ship.yaml --out data/models/grasp-evaluator.pt
#     python -c "from hgc.model.evaluator_scorer import export_evaluator as e; e('data/models/grasp-evaluator.pt')"
# Only the keys below differ from conf/default.yaml.
evaluator:
  rounds: 2                # rounds on its own mistakes (docs/evaluator.md), 12 train scenes each
  threads: 1               # the rounds were run beside another job
selection:
  candidates: both         # the rounds execute the pooled candidates' picks
# Evaluating with the shipped evaluator: its per-type calibration on the selection's own grasps
# (benchmarks/type_bias.py) is --set selection.type_bias=[0.47,0,-0.55,0,-0.92] (docs/results.md).
