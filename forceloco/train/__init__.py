"""Training: presets, the runner loop, checkpoints and logs."""
