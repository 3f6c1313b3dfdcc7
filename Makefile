# NPR Anatomy developer commands. Each target sets up what it needs on first use:
# Debian packages (tools/setup_system.sh) and the virtual environment .venv/ (requirements-dev.txt, then the
# add-on itself installed editable: `npr-anatomy` and `python -m npr_anatomy_addon` from any folder, and
# importable by Dask's scheduler and workers).
#   make demo    render the demo illustration (demo/ct_head.png) from the bundled sample scan
#   make test    run the test suite (real Blender via the bpy module, real scans)
#   make test-fast  the pure modules' tests only, without Blender (seconds)
#   make lint    ruff (pyflakes, pycodestyle, import order, naming; settings in pyproject.toml)
#   make build   build the installable extension zip into dist/
#   make bench   run the import and panel benchmarks (print timings and ratios)

VENV   := .venv
PY     := $(VENV)/bin/python

.PHONY: demo test test-fast lint build bench system clean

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
	@bash tools/setup_system.sh --test || echo "make test: could not install libcairo2 / chromium-headless-shell (root): the line-art tests need Cairo; the browser test skips without Chromium"
	$(PY) -m pytest

test-fast: $(VENV)/.installed
	$(PY) -m pytest tests/fast --confcutdir=tests/fast -p no:cacheprovider

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .

build: $(VENV)/.installed
	$(PY) tools/build_extension.py

bench: $(VENV)/.installed
	$(PY) bench/bench_import.py
	$(PY) bench/bench_panel.py

clean:
	rm -rf dist build demo .pytest_cache
