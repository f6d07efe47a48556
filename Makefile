# srl-priors — every target creates/refreshes the virtual environment it needs.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
LOCK   := requirements.lock
T      ?= 2
PROFILE ?= cpu
SEEDS  ?= 0,1,2
PORT   ?= 6006

.PHONY: install lock run test test-slow lint bench-sim bench bench-metrics bench-models table smoke dashboard clean

install: $(STAMP)

# The exact versions of requirements.lock (those the test suite passed with), then this project without
# resolving again. `pip install -e ".[dev]"` still works with pyproject.toml's open ranges (own torch).
$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -r $(LOCK)
	$(BIN)/python -m pip install -q --no-deps -e .
	touch $(STAMP)

# Refresh requirements.lock from pyproject.toml, pinning what this venv has (run after the suite passed in it,
# e.g. after `pip install -U <pkg>` + `make test`): uv resolves pyproject.toml's ranges + [dev] with the
# venv's `pip freeze` as constraints. A dependency added to pyproject.toml and not yet installed gets its newest
# compatible release.
lock:
	test -x $(BIN)/uv || { echo "make lock: needs $(BIN)/uv: run make install first"; exit 2; }
	$(BIN)/python -m pip freeze --exclude-editable > $(VENV)/lock-constraints.txt
	$(BIN)/uv pip compile pyproject.toml --extra dev -c $(VENV)/lock-constraints.txt \
		--python $(BIN)/python --annotation-style line --custom-compile-command "make lock" -o $(LOCK)

# Main job on a small default: srl-train generates the small dataset (+ preview.png) when it is missing or was
# made by an older scene version (dataset.auto_generate=true), then trains for a few minutes.
run: $(STAMP)
	$(BIN)/srl-train dataset=small_button

# Default test suite (fast: no `slow` marker).
test: $(STAMP)
	$(BIN)/ruff check .
	OMP_NUM_THREADS=2 $(BIN)/python -m pytest -q

test-slow: $(STAMP)
	OMP_NUM_THREADS=2 $(BIN)/python -m pytest -q -m slow

lint: $(STAMP)
	$(BIN)/ruff check .

bench-sim: $(STAMP)
	$(BIN)/python bench/bench_sim.py

bench-metrics: $(STAMP)
	$(BIN)/python bench/bench_metrics.py

bench-models: $(STAMP)
	$(BIN)/python bench/bench_models.py

bench: bench-sim bench-metrics bench-models

# Regenerate a paper table: make table T=3 PROFILE=cpu SEEDS=0,1,2
table: $(STAMP)
	$(BIN)/python -m sweeps.run table$(T) profile=$(PROFILE) seeds=$(SEEDS)

# Local dashboard (TensorBoard) on the run folders of outputs/ and multirun/ (runs trained with logger=tensorboard
# or logger=both): make dashboard [PORT=6006]; served on localhost only.
dashboard: $(STAMP)
	@dirs=""; for d in outputs multirun; do test -d $$d && dirs="$$dirs$${dirs:+,}$$d:$$d"; done; \
	test -n "$$dirs" || { echo "make dashboard: no outputs/ or multirun/ yet (train with logger=tensorboard first)"; exit 1; }; \
	echo "TensorBoard on $$dirs: open http://localhost:$(PORT)/ (Ctrl+C to stop)"; \
	$(BIN)/tensorboard --logdir_spec "$$dirs" --host localhost --port $(PORT)

clean:
	rm -rf outputs multirun .pytest_cache .ruff_cache
