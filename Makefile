# mavsim developer targets. Every target works on a fresh clone: it builds .venv first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install install-browser run test test-slow lint format bench bench-quick paper docs notebooks clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -qq --upgrade pip
	$(BIN)/python -m pip install -qq -e '.[dev,dask,notebooks]'
	touch $(STAMP)

## install-browser: Debian's headless Chromium for tests/browser (as root; never a
## browser download of its own). Does nothing when a chromium is already on the PATH.
install-browser:
	@if command -v chromium >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" != 0 ]; then echo "install-browser: run as root (apt-get install chromium)" >&2; exit 1; \
	else apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive \
	  apt-get install -y -qq --no-install-recommends chromium >/dev/null; fi

## run: the main job, offline, on the bundled 10x10 grid scenario
run: $(STAMP)
	$(BIN)/mavsim run scenarios/grid10.yaml

# The tests keep compiled bytecode (mavsim's, the tests' and pytest's rewritten plugins)
# under .pytest_cache, also where PYTHONDONTWRITEBYTECODE is set: each xdist worker and each
# mavsim child would otherwise compile them again (3-4 CPU-s a worker at collection).
PYTEST := PYTHONDONTWRITEBYTECODE= PYTHONPYCACHEPREFIX=$(CURDIR)/.pytest_cache/pycache \
	$(BIN)/python -m pytest

## test: the default test suite (the slow tier is `make test-slow`)
test: $(STAMP)
	$(PYTEST) -n auto -q

test-slow: $(STAMP)
	$(PYTEST) -n auto -q -m slow

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	$(BIN)/lint-imports

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

bench-quick: $(STAMP)
	$(BIN)/python benchmarks/run.py --quick

paper: $(STAMP)
	$(BIN)/mavsim paper --out paper $(if $(QUICK),--quick,)

## notebooks: JupyterLab on notebooks/, in the project's environment (its kernel is .venv's)
notebooks: $(STAMP)
	$(BIN)/jupyter lab notebooks/

docs: $(STAMP)
	$(BIN)/python -m mavsim.scenario > docs/scenarios.md

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .mypy_cache .ruff_cache .hypothesis runs sweeps paper
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
