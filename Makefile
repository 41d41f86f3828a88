# The only entry points; CI runs the same targets. Everything installs into .venv from
# pyproject.toml, so nothing depends on what the machine happens to have.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export JAX_ENABLE_X64 := 1
export PYTHONHASHSEED := 0
SCENE ?=
TEST_WORKERS ?= 2  # make test's pytest-xdist workers: one per core of the CI machine (2)
DURATIONS ?= 25  # the slowest tests make test prints (0: every test)
OUT ?= reports/out/demo

.PHONY: install demo test test-main background-other-isa background-check-wheel test-gate test-other-isa check-wheel test-all bench bench-gpu regress report stress lint format clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[reference,io,report,dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/python -m reference render $(SCENE) --out $(OUT)

# The tests, the regression gate against benchmarks/baselines/, and the wheel installed into
# a fresh environment run from outside the checkout (CI runs all three). Their processes
# (pytest's workers, the subprocess tests, regress, the wheel's commands) share compiled
# programs through JAX's persistent compilation cache, emptied when the run starts: a program
# compiles once per run, not once per process (docs/performance.md, "The test run's time").
# Only here: a benchmark's compile time is its measurement, so bench, bench-gpu and report
# never use it (their JSON records `compilation_cache`).
TEST_JAX_CACHE := $(CURDIR)/$(VENV)/jax-cache
test test-main test-gate check-wheel: export JAX_COMPILATION_CACHE_DIR := $(TEST_JAX_CACHE)
test test-main test-gate test-other-isa check-wheel: export JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS := 0.05
# CI certifies a fifth of the ray set (tests/test_certify.py; test-all and stress: all of it)
test test-main: export CERTIFY_FRACTION := 0.2
# The parts of make test (docs/testing.md, "make test's time"): the tests with the checks of
# shipped data (two workers), then the gate (which reads the programs the tests compiled from
# the run's cache); beside them from the start, at the lowest CPU priority (nice 19: they take
# the cores only when the tests leave one idle), the other-ISA run and the wheel check (whose
# install waits on the package index, not on the CPU). Each part's output is printed when it
# ends. (All four at full priority, 2026-12-24: 17:10 against 14:23 this way, the gate
# compiling beside the tests what the cache would have given it.)
test: $(STAMP)
	rm -rf $(TEST_JAX_CACHE) $(OTHER_ISA_JAX_CACHE)
	$(MAKE) --no-print-directory -j3 --output-sync=target test-main background-other-isa \
		background-check-wheel

test-main: $(STAMP)
	$(BIN)/python -m pytest -m "not slow and not gpu" -q -n $(TEST_WORKERS) --durations=$(DURATIONS) \
		--dist loadfile
	$(BIN)/python -m benchmarks regress --no-progress

background-other-isa: $(STAMP)
	@nice -n 19 $(MAKE) --no-print-directory test-other-isa

background-check-wheel: $(STAMP)
	@nice -n 19 $(MAKE) --no-print-directory check-wheel

# The checks of shipped data (pytest -m shipped) and the gate against benchmarks/baselines/.
test-gate: $(STAMP)
	$(BIN)/python -m pytest -m shipped -q -p no:cacheprovider
	$(BIN)/python -m benchmarks regress --no-progress

# The checks of shipped data (pytest -m shipped) and the gate again, one instruction-set
# level below this CPU's (tests/other_isa.py: NumPy's dispatch and XLA CPU's maximum ISA;
# docs/testing.md): numbers made on another x86-64 CPU must pass them too. Its own compile
# cache: programs compiled for this CPU's level are not reused there.
OTHER_ISA_JAX_CACHE := $(CURDIR)/$(VENV)/jax-cache-other-isa
test-other-isa: export JAX_COMPILATION_CACHE_DIR := $(OTHER_ISA_JAX_CACHE)
test-other-isa: $(STAMP)
	$(BIN)/python tests/other_isa.py -- $(BIN)/python -m pytest -m shipped -q -p no:cacheprovider
	$(BIN)/python tests/other_isa.py -- $(BIN)/python -m benchmarks regress --no-progress \
		--out reports/out/regress-other-isa

# The wheel as a user's CI installs it (not editable, fresh venv, dependencies from the index),
# gating a renderer from a folder outside the checkout (README, "A gate in your CI").
check-wheel: $(STAMP)
	PY=$(PY) .ci/check-wheel

# Property-based fuzzing of both renderers at 10,000 examples per property (CI runs 12),
# the full numerical stress grid (CI runs a subset) and the certification of the reference's
# error bound on 5.5e4 rays (CI: 1.1e4): hypothesis prints the examples tried per test, the
# grid and the certification what each case measured (also reports/out/stress/stress.json).
stress: $(STAMP)
	HYPOTHESIS_PROFILE=stress $(BIN)/python -m pytest tests/test_fuzz.py tests/test_stress.py \
		tests/test_certify.py \
		-q --hypothesis-show-statistics -p no:cacheprovider

regress: $(STAMP)
	$(BIN)/python -m benchmarks regress

test-all: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python -m benchmarks.bench.formulations --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.fast_configs --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.shift --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.disk --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.disk_frame --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.disk_accuracy --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.disk_rays --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.disk_gate --out reports/out/bench
	$(BIN)/python -m benchmarks.bench.pixel_truth --out reports/out/bench
	$(BIN)/python -m benchmarks timing --out reports/out/bench/timing
	$(BIN)/python -m benchmarks.bench.xla_costs --out reports/out/bench

# The GPU benchmark: runs with the machine's own python (jax with CUDA, diffrax, equinox,
# numpy, scipy), installs nothing and needs no .venv; < 5 min on one GPU.
bench-gpu:
	PYTHONPATH=. $(PY) -m benchmarks.bench.gpu --out reports/out/bench-gpu

# Figures and tables for papers (reports/out/$(RUN)/): the harness at a reduced size, then
# the report. REPORT_SIZE and the harness folders can be overridden.
RUN ?= report
REPORT_DATA ?= reports/out/report-data
REPORT_SIZE ?= 160x90
REPORT_CONFIGS := --config thesis --config thesis-linear --config thesis-f16 --config thesis-f64 \
	--config thesis-gpu --config thesis-gpu-f16 --config sigma --config sigma-f16 --config sigma-f64
# the disk catalogue by name (disk/<name>: its frames are named so)
DISK_SCENES := $(patsubst benchmarks/scenes/%.toml,%,$(sort $(wildcard benchmarks/scenes/disk/*.toml)))
# the published methods and the example beside them (peers/: the public interface only)
REPORT_PEERS := --renderer bruneton2020 --renderer bruneton2020-sphere --renderer weak-field
report: $(STAMP)
	$(BIN)/python -m benchmarks compare --images --size $(REPORT_SIZE) $(REPORT_CONFIGS) \
		$(REPORT_PEERS) --out $(REPORT_DATA)/compare
	$(BIN)/python -m benchmarks sweep --size 96x54 --timing-size 1920x1080 --repeats 2 \
		--out $(REPORT_DATA)/sweep
	$(BIN)/python -m benchmarks horizon --size 64x36 --trajectory-size $(REPORT_SIZE) \
		--frames 21 --config thesis --config sigma --renderer bruneton2020-sphere \
		--out $(REPORT_DATA)/horizon
	$(BIN)/python -m benchmarks geodesics --out $(REPORT_DATA)/geodesics
	$(BIN)/python -m benchmarks timing --size 640x360 --repeats 3 $(REPORT_CONFIGS) \
		--config exact --renderer bruneton2020-sphere --out $(REPORT_DATA)/timing
	$(BIN)/python -m benchmarks cone --out $(REPORT_DATA)/cone
	$(BIN)/python -m benchmarks drift --out $(REPORT_DATA)/drift
	$(BIN)/python -m benchmarks shift --out $(REPORT_DATA)/shift
	$(BIN)/python -m benchmarks antialias --out $(REPORT_DATA)/antialias
	$(BIN)/python -m reference bands --out $(REPORT_DATA)/bands
	$(BIN)/python -m reference luminet --out $(REPORT_DATA)/luminet
	$(BIN)/python -m benchmarks compare $(DISK_SCENES) --images --size $(REPORT_SIZE) \
		--config sigma --config sigma-f16 --config sigma-f64 --config exact \
		--out $(REPORT_DATA)/compare-disk
	$(BIN)/python -m benchmarks compare $(DISK_SCENES) --images --size $(REPORT_SIZE) \
		--config sigma --renderer bruneton2020 --scene-set disk.max_order=1 \
		--out $(REPORT_DATA)/compare-disk-k1
	$(BIN)/python -m benchmarks compare reports/scenes/disk-fall.toml --images --config sigma \
		--out $(REPORT_DATA)/disk-fall
	$(BIN)/python -m benchmarks ring --config sigma --config exact --renderer bruneton2020 \
		--out $(REPORT_DATA)/ring
	$(BIN)/python -m reports --data $(REPORT_DATA) --run $(RUN)

lint: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format . && $(BIN)/ruff check --fix .

clean:
	rm -rf reports/out .pytest_cache .ruff_cache .hypothesis
