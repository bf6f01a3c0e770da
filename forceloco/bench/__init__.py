"""Benchmarks: speed and memory figures measured side by side with a reference, JSON out."""
