# NPR Anatomy developer commands. Each target sets up what it needs on first use:
# Debian packages (tools/setup_system.sh) and the virtual environment .venv/ (requirements-dev.txt, then the
# add-on itself installed editable: `npr-anatomy` and `python -m npr_anatomy_addon` from any folder, and
# importable by Dask's scheduler and workers).
#   make demo    render the demo illustration (demo/ct_head.png) from the bundled sample scan
#   make test    run the test suite (real Blender via the bpy module, real scans) on every core (pytest-xdist:
#                one worker process per logical CPU, at most TEST_MAX_WORKERS; a test module's tests in one
#                worker, so its module-scoped renders run once); `make test TEST_WORKERS=0` runs it serially
#   make test-fast  the pure modules' tests only, without Blender (seconds)
#   make lint    ruff check (pyflakes, pycodestyle, import order, naming) and ruff format --check (settings in
#                pyproject.toml); the format check fails the target once the tree's format commit is listed in
#                .git-blame-ignore-revs (before that it only says how many files it would reformat)
#   make format  ruff format . (the one formatting style; run it before committing)
#   make typecheck  basedpyright (basic mode) on the pure stages and shader_nodes, bpy typed by fake-bpy-module
#   make build   build the installable extension zip into dist/
#   make bench   run the import and panel benchmarks (print timings and ratios)
#   make bench-bioxelnodes-setup  fetch BioxelNodes 2.0.3 (GitHub, PyPI: needs the network) into
#                .bench-bioxelnodes for the import benchmark's comparison (BIOXELNODES_DIR=DIR elsewhere);
#                then: .venv/bin/python bench/bench_import.py --bioxelnodes .bench-bioxelnodes
#   make docs    build the documentation site into site/ (mkdocs build --strict; mkdocs.yml)

VENV   := .venv
PY     := $(VENV)/bin/python
TYPINGS := .typings
TEST_WORKERS ?= logical
TEST_MAX_WORKERS ?= 4

.PHONY: demo test test-fast lint format typecheck build bench bench-bioxelnodes-setup docs system clean

$(VENV)/.installed: requirements-dev.txt requirements-batch.txt pyproject.toml
	@bash tools/setup_system.sh
	@py=$$(command -v python3.11 || command -v python3); \
	  $$py -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else "Python 3.11 is needed (bpy 5.0.1), found " + sys.version)' && \
	  echo "creating $(VENV) with $$py" && $$py -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements-dev.txt
	$(PY) -m pip install --quiet -e .
	@touch $@

system:
	bash tools/setup_system.sh

demo: $(VENV)/.installed
	$(PY) -m npr_anatomy_addon demo --output demo/ct_head.png

test: $(VENV)/.installed
	@bash tools/setup_system.sh --test || echo "make test: could not install libcairo2 / chromium-headless-shell / inkscape (root): the line-art tests need Cairo; the browser and Inkscape tests skip without them"
	$(PY) -m pytest -n $(TEST_WORKERS) --maxprocesses $(TEST_MAX_WORKERS) --dist loadfile

test-fast: $(VENV)/.installed
	$(PY) -m pytest tests/fast --confcutdir=tests/fast -p no:cacheprovider

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	@if grep -qE '^[0-9a-f]{40}' .git-blame-ignore-revs 2>/dev/null; then \
	  echo "$(VENV)/bin/ruff format --check ."; $(VENV)/bin/ruff format --check .; \
	else \
	  $(VENV)/bin/ruff format --check . >/dev/null 2>&1 || echo "make lint: ruff format --check not enforced yet:" \
	    "$$($(VENV)/bin/ruff format --check . 2>&1 | tail -1) (no format commit in .git-blame-ignore-revs)"; \
	fi

format: $(VENV)/.installed
	$(VENV)/bin/ruff format .

# bpy's stubs beside the tree, not in .venv (see requirements-typing.txt)
$(TYPINGS)/.installed: requirements-typing.txt
	rm -rf $(TYPINGS)
	$(PY) -m pip install --quiet --no-deps --target $(TYPINGS) -r requirements-typing.txt
	@touch $@

typecheck: $(VENV)/.installed $(TYPINGS)/.installed
	$(VENV)/bin/basedpyright

build: $(VENV)/.installed
	$(PY) tools/build_extension.py

docs: $(VENV)/.installed
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

bench: $(VENV)/.installed
	$(PY) bench/bench_import.py
	$(PY) bench/bench_panel.py

BIOXELNODES_DIR ?= .bench-bioxelnodes
bench-bioxelnodes-setup: $(VENV)/.installed
	bench/setup_bioxelnodes.sh $(BIOXELNODES_DIR)

clean:
	rm -rf dist build demo site .pytest_cache $(TYPINGS)
