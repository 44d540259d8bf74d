# make scene=drill   set up what is missing, then run the pipeline on a scene
# make test          set up what is missing, then run the test suite (slow tests included)
scene ?= drill
instruction ?=
PY := .venv/bin/python
BLADA := $(PY) -m pipeline.cli
export OMP_WAIT_POLICY := PASSIVE
export HF_HUB_OFFLINE := 1
export MUJOCO_GL ?= egl
export NUMBA_CACHE_DIR ?= $(CURDIR)/.cache/numba

.PHONY: all run setup test test-fast bench eval report clean
all: run

setup:
	@bash setup/setup.sh

run: setup
	$(BLADA) run --scene $(scene) $(if $(instruction),--instruction "$(instruction)")

# the report tests open the HTML report in headless Chromium (Debian's package)
test:
	@BLADA_WITH_BROWSER=1 bash setup/setup.sh
	$(PY) -m pytest -q -p no:cacheprovider

test-fast: setup
	$(PY) -m pytest -q -m "not slow"

bench: setup
	$(PY) -m bench.run_all

eval: setup
	$(BLADA) eval all

report: setup
	$(BLADA) report --scene $(scene)

clean:
	rm -rf .blada .cache/numba
