"""Deployment: ONNX export (needs torch), the torch-free runtime, sim-to-sim and the Go1 adapter."""
