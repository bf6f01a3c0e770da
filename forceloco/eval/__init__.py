"""Evaluation: metrics (§IV-C), controllers loaded from checkpoints, protocols and checks."""
