# base-placement: every target sets up .venv first (system packages, then Python packages).
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Debian packages: EGL/OpenGL for MuJoCo's headless renderer, libusb and libgomp for Open3D.
APT_PACKAGES := libegl1 libopengl0 libgl1-mesa-dri libglx-mesa0 libusb-1.0-0 libgomp1
OUT ?= out

.PHONY: setup demo test bench experiment plan-example clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $(APT_PACKAGES) >/dev/null; \
	else echo "note: not root or no apt-get; install $(APT_PACKAGES) yourself"; fi
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip 2>&1 | { grep -v '^WARNING: Location' || true; }
	$(BIN)/python -m pip install -q -e ".[test]" 2>&1 | { grep -v '^WARNING: Location' || true; }
	touch $(STAMP)

## The main job: the simulated demo, end to end.
demo: setup
	$(BIN)/base-placement demo --out $(OUT)/demo

## The test suite (what .ci/run runs).
test: setup
	MUJOCO_GL=egl $(BIN)/python -m pytest -q

bench: setup
	$(BIN)/base-placement bench

## The paper's 12-cell grasping experiment in simulation, both approaches (about 2 minutes).
experiment: setup
	$(BIN)/base-placement sim experiment --trials 5 --out $(OUT)/experiment

## Algorithm 1 alone, on the bundled example scene.
plan-example: setup
	$(BIN)/base-placement plan --map examples/dining_room/map.yaml --cloud examples/dining_room/cloud.ply \
		--object 0.2 -0.2 0.79 --object-size 0.05 0.1 --robot-pose 1.5 -2.0 2.0 --figure $(OUT)/example/plan.png

clean:
	rm -rf $(OUT) .pytest_cache
