"""Latency of one 50 Hz tick (observation, history update, inference) on one thread:
torch eager vs onnxruntime, the same runtime code and the same exported graph, one process,
each closing the loop on a simulated Go1 so that the readings are real."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from forceloco.bench.common import report
from forceloco.deploy.export import load_module, onnx_bytes, torch_backend
from forceloco.deploy.runtime import Runtime
from forceloco.deploy.single_robot import SimGo1
from forceloco.robot import go1

TARGET_MEDIAN_US = 50.0  # onnxruntime, this box


def _latencies_us(runtime: Runtime, ticks: int, warmup: int) -> np.ndarray:
    """Closed loop on a simulated Go1 (training physics); only `runtime.step` is timed."""
    sim = SimGo1("training", go1.PHYSICS_DT)
    runtime.reset()
    command = np.array([0.5, 0.0, 0.0])
    out = np.empty(ticks)
    for k in range(warmup + ticks):
        reading = sim.reading()
        start = time.perf_counter()
        q_des = runtime.step(reading, command).q_des
        if k >= warmup:
            out[k - warmup] = (time.perf_counter() - start) * 1e6
        sim.tick(q_des)
    return out


def run(checkpoint: Path, ticks: int, json_path: Path | None) -> dict:
    module, spec = load_module(checkpoint)
    runtimes = {
        "torch eager": Runtime(torch_backend(module, threads=1), spec),
        "onnxruntime": Runtime(onnx_bytes(module), spec, threads=1),
    }
    result: dict = {"checkpoint": str(checkpoint), "ticks": ticks, "threads": 1, "backends": {}}
    rows = []
    for name, rt in runtimes.items():
        lat = _latencies_us(rt, ticks, warmup=200)
        stats = {"median_us": float(np.median(lat)), "p99_us": float(np.percentile(lat, 99))}
        result["backends"][name] = stats
        rows.append((name, f"median {stats['median_us']:7.1f} µs   p99 {stats['p99_us']:7.1f} µs"))
    ort_median = result["backends"]["onnxruntime"]["median_us"]
    result["speedup_median"] = result["backends"]["torch eager"]["median_us"] / ort_median
    result["target_median_us"] = TARGET_MEDIAN_US
    result["target_met"] = ort_median <= TARGET_MEDIAN_US
    rows.append(("onnxruntime vs torch", f"{result['speedup_median']:.2f}× faster (median)"))
    rows.append(
        (
            "target",
            f"onnxruntime median ≤ {TARGET_MEDIAN_US:.0f} µs: {'met' if result['target_met'] else 'NOT met'}",
        )
    )
    report(f"one 50 Hz tick, 1 thread, {ticks} ticks ({checkpoint})", rows, result, json_path)
    return result
