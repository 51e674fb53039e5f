# Two entry points for a fresh machine:
#   make demo   - builds .venv and runs `concretize demo`
#   make test   - builds .venv with the test tools and Ray, runs ruff + pytest (what CI runs)
#   make test-fast - the same without the tests marked slow, for the edit-test loop
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
RAY    := $(VENV)/.installed-ray
# pytest-xdist workers: CI is a 2-core machine; each test file runs whole on one worker (its fixtures once).
JOBS   ?= 2
PYTEST := $(BIN)/pytest -n $(JOBS) --dist loadfile

.PHONY: demo test test-fast lint bench-quick bench-paper clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The test suite also runs the benchmark's pairs as Ray tasks: the `ray` extra (about 20 s and 260 MB).
$(RAY): $(STAMP)
	$(BIN)/pip install --quiet -e '.[dev,ray]'
	touch $(RAY)

demo: $(STAMP)
	$(BIN)/concretize demo

test: $(RAY)
	$(BIN)/ruff check src tests benchmarks
	$(PYTEST)

# The tests not marked slow: every module, about 115 s of CPU time over the JOBS workers (README, measured;
# make test runs them all, about 660 s of CPU).
test-fast: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/pytest -m "not slow" -n $(JOBS) --dist loadfile

# The paper's evaluation: `quick` (under 3 minutes, run by CI) and `paper` (hours).
bench-quick: $(STAMP)
	rm -f results/quick.jsonl
	$(BIN)/concretize bench --suite quick --workers 2 --results results/quick.jsonl
	$(BIN)/concretize report results/quick.jsonl --out results/quick

bench-paper: $(STAMP)
	$(BIN)/concretize bench --suite paper --workers 2 --results results/paper.jsonl
	$(BIN)/concretize report results/paper.jsonl --out docs/results

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

clean:
	rm -rf $(VENV)
