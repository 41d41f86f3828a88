# The only entry points; CI runs the same targets. Everything installs into .venv from
# pyproject.toml, so nothing depends on what the machine happens to have.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export JAX_ENABLE_X64 := 1
export PYTHONHASHSEED := 0
SCENE ?=
OUT ?= reports/out/demo

.PHONY: install demo test test-all bench regress lint format clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[reference,io,report,dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/python -m reference render $(SCENE) --out $(OUT)

# The tests, then the regression gate against benchmarks/baselines/ (CI runs both).
test: $(STAMP)
	$(BIN)/python -m pytest -m "not slow and not gpu" -q
	$(BIN)/python -m benchmarks regress --no-progress

regress: $(STAMP)
	$(BIN)/python -m benchmarks regress

test-all: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python -m benchmarks.bench_reference --out reports/out/bench
	$(BIN)/python -m benchmarks.bench_fastpath --out reports/out/bench
	$(BIN)/python -m benchmarks timing --out reports/out/bench/timing

lint: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format . && $(BIN)/ruff check --fix .

clean:
	rm -rf reports/out .pytest_cache .ruff_cache .hypothesis
