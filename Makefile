# Two entry points: `make demo` and `make test`. Both create .venv when missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow check lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# Re-install when the project's metadata changes. torch goes first, pinned: this
# machine holds its CPU build, and a looser requirement would pull a CUDA build.
$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/d2a-bench generate --env D2A-PickPlace-v0 --episodes 6 --seed 0 --out demo_out/dataset --workers 2
	$(BIN)/d2a-bench validate demo_out/dataset
	$(BIN)/d2a-bench preview demo_out/dataset --out demo_out/preview
	$(BIN)/d2a-bench export-cases --episodes 4 --seed 1000000 --out demo_out/cases --format all
	$(BIN)/d2a-bench evaluate --method ours --episodes 4 --seed 1000000 --out demo_out/ours --workers 2
	@echo "Preview: demo_out/preview/{contact_sheet.png,episodes.gif,references.png}; cases: demo_out/cases/FORMAT.md"
	@echo "Scored the shipped Draw2Act generator on 4 cases: demo_out/ours/{index.html,results.md,results.png,cases/}"

test: $(STAMP)
	$(BIN)/python -m pytest -q

# The tests marked slow (the paper path, torchrun, Ray, mypy, many-seed statistics); .ci/run runs them.
test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

check: $(STAMP)
	$(BIN)/d2a-bench check --suite smoke --workers 2 --out d2a_check/smoke

lint: $(STAMP)
	$(BIN)/ruff check d2a_bench tests benchmarks
	$(BIN)/ruff format --check d2a_bench tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_env_step.py
	$(BIN)/python benchmarks/bench_expert.py

clean:
	rm -rf $(VENV) demo_out d2a_check build dist
