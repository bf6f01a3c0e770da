"""The machine description recorded by training logs, evaluation parts and benchmarks."""

from forceloco.hardware import cpu_model, machine

EPYC = "processor\t: 0\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse2 avx avx2 {}\n\nprocessor\t: 1\n"


def test_machine_names_the_widest_vector_extension():
    assert machine(EPYC.format("avx512f avx512_bf16")) == "AMD EPYC (AVX-512)"
    assert machine(EPYC.format("fma")) == "AMD EPYC (AVX2)"
    assert cpu_model(EPYC.format("avx512f")) == "AMD EPYC"


def test_machine_without_flags_or_cpuinfo():
    assert machine("model name : Some CPU\n") == "Some CPU"
    assert machine("") == "" and cpu_model("") == ""
    # arm64 kernels list 'Features' and may give no model name: nothing to name then
    assert machine("Features\t: fp asimd\n") == ""


def test_machine_of_this_process_starts_with_its_model():
    assert machine().startswith(cpu_model())
