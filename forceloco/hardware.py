"""The machine a process runs on, as training logs, evaluation parts and benchmarks record it."""

from __future__ import annotations

from pathlib import Path

#: /proc/cpuinfo flag → name, widest first: the vector extension float kernels dispatch on
VECTOR_ISAS = (("avx512f", "AVX-512"), ("avx2", "AVX2"), ("avx", "AVX"), ("asimd", "NEON"))


def _cpuinfo() -> str:
    try:
        return Path("/proc/cpuinfo").read_text()
    except OSError:
        return ""


def _field(text: str, *names: str) -> str:
    """The first value of any of the fields `names` in cpuinfo `text`, else ''."""
    lines = (line.split(":", 1) for line in text.splitlines() if ":" in line)
    return next((value.strip() for key, value in lines if key.strip() in names), "")


def cpu_model(text: str | None = None) -> str:
    """The CPU's model name from /proc/cpuinfo (Linux; or from `text`), else ''."""
    return _field(_cpuinfo() if text is None else text, "model name")


def machine(text: str | None = None) -> str:
    """The CPU's model and its widest vector extension, e.g. 'AMD EPYC (AVX-512)'. Boxes
    sold under one model name differ in it, and float results follow it (kernels dispatch
    on it), so evaluation parts record both; '' where /proc/cpuinfo is missing."""
    text = _cpuinfo() if text is None else text
    model, flags = cpu_model(text), set(_field(text, "flags", "Features").split())
    isa = next((name for flag, name in VECTOR_ISAS if flag in flags), "")
    return f"{model} ({isa})" if model and isa else model
