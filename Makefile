# srl-priors — every target creates/refreshes the virtual environment it needs.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
LOCK   := requirements.lock
T      ?= 2
PROFILE ?= cpu
SEEDS  ?=
# (empty: the sweep definition's own seeds: 0-4 for tables 1-4, 0-2 for the RL table)
PORT   ?= 6006

.PHONY: install lock run test test-slow lint bench-sim bench bench-metrics bench-models bench-loop bench-cache \
	bench-growth bench-sweep bench-gpu bench-viewer bench-losses bench-faults table rl-table benchmark smoke dashboard clean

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

# Loop benchmarks (docs/benchmarks.md); they read the 64 px static_button_distractors dataset under $(DATA_ROOT).
DATA_ROOT ?= data
BENCH_DATA := $(DATA_ROOT)/static_button_distractors-64px

$(BENCH_DATA): $(STAMP)
	$(BIN)/python -m sim.generate dataset=static_button_distractors image_size=64 data_root=$(DATA_ROOT)

bench-loop: $(STAMP) $(BENCH_DATA)
	PYTHONPATH=. $(BIN)/python bench/bench_loop.py --data $(BENCH_DATA)

bench-cache: $(STAMP) $(BENCH_DATA)
	PYTHONPATH=. $(BIN)/python bench/bench_cache.py --data $(BENCH_DATA)

bench-growth: $(STAMP) $(BENCH_DATA)
	PYTHONPATH=. $(BIN)/python bench/bench_growth.py --data $(BENCH_DATA)

bench-sweep: $(STAMP) $(BENCH_DATA)
	PYTHONPATH=. $(BIN)/python bench/bench_sweep.py --data-root $(DATA_ROOT)

# On a CUDA machine (stops with a one-line message without CUDA); generates the 224 px dataset when missing.
bench-gpu: $(STAMP) $(BENCH_DATA)
	PYTHONPATH=. $(BIN)/python bench/bench_gpu.py --data $(BENCH_DATA) --paper-data $(DATA_ROOT)/static_button_distractors-224px

# Step time of the five priors + each of srl-zoo's model losses (issue 19); small_button is generated when missing.
bench-losses: $(STAMP)
	PYTHONPATH=. $(BIN)/python bench/bench_losses.py --data $(DATA_ROOT)/small_button-64px

# viewer.html: size and load time in headless Chromium at 60 / 5 200 / 18 750 frames (DATA=<dataset folder>: its frames)
bench-faults: $(STAMP)
	$(BIN)/python bench/bench_faults.py

bench-viewer: $(STAMP)
	PYTHONPATH=. $(BIN)/python bench/bench_viewer.py $(if $(DATA),--data $(DATA))

bench: bench-sim bench-metrics bench-models bench-loop bench-cache bench-growth

# Regenerate a paper table: make table T=3 PROFILE=cpu [SEEDS=0,1,2,3,4]
table: $(STAMP)
	$(BIN)/python -m sweeps.run table$(T) profile=$(PROFILE) $(if $(SEEDS),seeds=$(SEEDS))

# The RL table on dataset 2 (docs/rl.md): make rl-table [SEEDS=0,1,2] [REUSE=<table2 sweep folder>] [STEPS=81920]
rl-table: $(STAMP)
	$(BIN)/python -m sweeps.run rl_table2 $(if $(SEEDS),seeds=$(SEEDS)) $(if $(REUSE),reuse=$(REUSE)) $(if $(STEPS),total_steps=$(STEPS))

# Local dashboard (TensorBoard) on the run folders of outputs/ and multirun/ (runs trained with logger=tensorboard
# or logger=both): make dashboard [PORT=6006]; served on localhost only.
dashboard: $(STAMP)
	@dirs=""; for d in outputs multirun; do test -d $$d && dirs="$$dirs$${dirs:+,}$$d:$$d"; done; \
	test -n "$$dirs" || { echo "make dashboard: no outputs/ or multirun/ yet (train with logger=tensorboard first)"; exit 1; }; \
	echo "TensorBoard on $$dirs: open http://localhost:$(PORT)/ (Ctrl+C to stop)"; \
	$(BIN)/tensorboard --logdir_spec "$$dirs" --host localhost --port $(PORT)

clean:
	rm -rf outputs multirun .pytest_cache .ruff_cache

# The whole benchmark (issue 39): every committed column of tables 1-4 (the anchors' too) and the RL table, one
# resumable command (about 14 h on 2 cores by the committed times; the same command resumes; it prints its estimate
# first): make benchmark PROFILE=cpu [BENCH_DIR=multirun/benchmark-cpu] [SEEDS=...] [PARTS=table1,rl] [DRY_RUN=true]
# Time left: python -m sweeps.run status sweep_dir=$(BENCH_DIR)
BENCH_DIR ?= multirun/benchmark-$(PROFILE)
benchmark: $(STAMP)
	$(BIN)/python -m sweeps.run benchmark columns=all profile=$(PROFILE) rl=true sweep_dir=$(BENCH_DIR) \
		$(if $(SEEDS),seeds=$(SEEDS)) $(if $(PARTS),parts=$(PARTS)) $(if $(DRY_RUN),dry_run=$(DRY_RUN))
