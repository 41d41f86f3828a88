import os

import jax

jax.config.update("jax_enable_x64", True)  # before anything creates an array
import hypothesis

# deadline=None: the first call of each shape compiles. derandomize: CI is reproducible.
hypothesis.settings.register_profile(
    "ci", derandomize=True, deadline=None, max_examples=12, print_blob=True
)
# `make stress`: 10,000 examples per property (HYPOTHESIS_STRESS_EXAMPLES=N for a shorter run).
hypothesis.settings.register_profile(
    "stress",
    deadline=None,
    max_examples=int(os.environ.get("HYPOTHESIS_STRESS_EXAMPLES", "10000")),
)
hypothesis.settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

import pytest  # noqa: E402

_STRESS: list = []


@pytest.fixture(scope="session")
def stress_log():
    """(case, measured) pairs from tests/test_stress.py, printed and written at the end."""
    return _STRESS


# `make test` runs the suite on two xdist workers (one per core): each worker's stress cases
# travel to the controller in its workeroutput, which prints and writes them all.
def pytest_sessionfinish(session):
    out = getattr(session.config, "workeroutput", None)
    if out is not None:  # in an xdist worker
        out["stress"] = [[n, r] for n, r in _STRESS]


@pytest.hookimpl(optionalhook=True)  # an xdist hook: valid without xdist too
def pytest_testnodedown(node, error):
    _STRESS.extend((n, r) for n, r in getattr(node, "workeroutput", {}).get("stress", []))


def pytest_terminal_summary(terminalreporter):
    if not _STRESS:
        return
    from diskio import write_json

    tr = terminalreporter
    tr.section(f"stress grid: {len(_STRESS)} cases")
    for name, row in sorted(_STRESS, key=lambda c: c[0]):
        tr.write_line(f"{name}: {row}")
    path = os.path.join("reports", "out", "stress", "stress.json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    write_json(path, {"cases": [{"case": n, **r} for n, r in sorted(_STRESS, key=lambda c: c[0])]})
    tr.write_line(f"wrote {path}")


def _maps() -> int:
    try:
        with open("/proc/self/maps") as f:
            return sum(1 for _ in f)
    except OSError:
        return -1


@pytest.fixture(autouse=True, scope="module")
def _free_compiled_programs(request):
    """Each test module's compiled programs are dropped when it ends (jax.clear_caches).
    Kept for the whole session, every executable XLA CPU compiled stays mapped: the full suite
    (~450 tests) crashed inside XLA's compiler (SIGABRT, then SIGSEGV, in test_stress) with
    8 GB resident, a module that passes alone. Each executable holds ~5.4 memory mappings
    (measured: 200 compilations of one small function, 423 -> 1,496 mappings, 505 after
    clear_caches), and the kernel's vm.max_map_count (65,530 here) bounds a process's
    mappings: some 12,000 programs. BH_TEST_MAPS=path logs the mapping count per module."""
    yield
    log = os.environ.get("BH_TEST_MAPS")
    if log:
        with open(log, "a") as f:
            f.write(f"{request.module.__name__} {_maps()}\n")
    jax.clear_caches()
