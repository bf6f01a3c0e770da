"""Offscreen rendering of Go1 rollouts (videos, stills) with the applied force drawn."""
