"""Run a command as if on a CPU one instruction-set level below this one (docs/testing.md,
"Numbers made on another CPU"): `python tests/other_isa.py [--print] -- COMMAND ...`.

It sets the two supported switches that change which code paths the libraries take:

- NumPy's runtime dispatch, `NPY_DISABLE_CPU_FEATURES`: the dispatched groups at and above
  the machine's best are disabled (on an AVX-512 machine X86_V4 and the AVX512_* groups,
  leaving the AVX2 paths; on an AVX2 machine X86_V3 too, leaving the SSE4.2 baseline). This
  changes NumPy's SIMD loops and its SVML transcendental functions (AVX-512 only).
- XLA CPU's code generation, `--xla_cpu_max_isa` in `XLA_FLAGS` (AVX2 below AVX-512, AVX
  below AVX2: no FMA, no integer AVX2): vector width and the instructions LLVM may use.
  Not SSE4_2: on jax 0.10.2 XLA's JIT then fails to link some programs ("Failed to
  materialize symbols", float16 conversions among them; 65 tests failed so).

What it cannot simulate: OpenBLAS picks its kernel from the CPU's identity at load time (the
variables that override that are the machine's, and the rule is not to set them in tests or
CI), so BLAS reductions round as this CPU's kernel does; glibc's libm picks its own variants;
another vendor's CPU at the same level (AMD's and Intel's FMA and SIMD results are IEEE, the
same for the same instructions, so the level is what matters). A check passing under it has
seen one other set of roundings, not all of them."""

import os
import sys

from numpy._core import _multiarray_umath as _mu

# NumPy's dispatch groups (numpy >= 2.4), lowest first, and XLA's name for the level below each
LEVELS = (("X86_V3", "AVX"), ("X86_V4", "AVX2"))
ABOVE = {"X86_V3": ("X86_V3", "X86_V4", "AVX512_ICL", "AVX512_SPR"),
         "X86_V4": ("X86_V4", "AVX512_ICL", "AVX512_SPR")}  # fmt: skip


def lower_level_env(environ=None) -> tuple[dict, str]:
    """(environment, description) one level below this machine's best dispatched level."""
    env = dict(os.environ if environ is None else environ)
    have = {k for k, v in _mu.__cpu_features__.items() if v}
    dispatch = set(_mu.__cpu_dispatch__)
    best = [(group, xla) for group, xla in LEVELS if group in have and group in dispatch]
    if not best:
        raise SystemExit(
            "other_isa: this CPU has only NumPy's baseline (X86_V2, SSE4.2): there is no lower "
            "level to simulate."
        )
    group, xla = best[-1]
    off = [g for g in ABOVE[group] if g in dispatch]
    env["NPY_DISABLE_CPU_FEATURES"] = " ".join(off)
    env["XLA_FLAGS"] = (env.get("XLA_FLAGS", "") + f" --xla_cpu_max_isa={xla}").strip()
    npy, xla_flags = env["NPY_DISABLE_CPU_FEATURES"], env["XLA_FLAGS"]
    return env, f"NPY_DISABLE_CPU_FEATURES='{npy}' XLA_FLAGS='{xla_flags}'"


def main(argv) -> int:
    if "--" not in argv:
        print(__doc__.splitlines()[1], file=sys.stderr)
        return 2
    cmd = argv[argv.index("--") + 1 :]
    env, desc = lower_level_env()
    print(f"other_isa: {desc}", flush=True)
    if "--print" in argv[: argv.index("--")] or not cmd:
        return 0
    os.execvpe(cmd[0], cmd, env)
    return 1  # not reached


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
