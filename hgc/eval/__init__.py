"""Evaluation in MuJoCo: the protocol, its figures, and the methods it compares."""
