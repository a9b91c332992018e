# The front door. Every target does its own set-up first, so each works on a fresh clone.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.pacman-installed
MSGS_STAMP := $(VENV)/.pacman-msgs-built

.PHONY: setup test demo bench clean

setup: $(STAMP) $(MSGS_STAMP)

# Reinstall only when the dependency list changes: a second `make setup` is a no-op.
$(STAMP): pyproject.toml tools/00_pacman_ros_localhost.pth
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -e '.[build,test]'
	cp tools/00_pacman_ros_localhost.pth "$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/"
	touch $@

# Build pacman_msgs into the venv; rebuilt when an interface or the build files change.
$(MSGS_STAMP): $(STAMP) $(wildcard msgs/msg/*.msg msgs/srv/*.srv) msgs/CMakeLists.txt msgs/package.xml tools/build_msgs.sh tools/fix_wheel_targets.cmake
	bash tools/build_msgs.sh $(VENV)
	touch $@

test: setup
	$(PY) -m pytest

demo: setup
	$(PY) -m pacman_ros.tools.demo --params params/halfcheetah_vel.yaml --out out/demo

bench: setup
	@echo "make bench: benchmarks are run one by one from bench/ (see README)" >&2; exit 2

clean:
	rm -rf $(VENV) build
