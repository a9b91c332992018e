# The front door. Every target does its own set-up first, so each works on a fresh clone.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.pacman-installed
MSGS_STAMP := $(VENV)/.pacman-msgs-built
# Every layer: the robot's base install plus the extras (pyproject.toml says what each holds).
EXTRAS := test,sim,train,experiments,metaworld,interop
# Wheels of the base install (and of the project's build backend), kept so that a fresh venv with the base
# install alone builds without the network (tests/test_base_install.py); the project venv installs from them too.
WHEELS := build/wheels

.PHONY: setup system-tools lint test suite demo bench clean

setup: $(STAMP) system-tools

# Debian tools the multi-host tests use (network namespaces, packet loss). Set-up installs nothing outside the
# repository: where one is missing it prints the apt line, and those tests skip with the same reason.
SYSTEM_TOOLS := ip:iproute2 iptables:iptables
system-tools:
	@missing=""; for t in $(SYSTEM_TOOLS); do command -v $${t%%:*} >/dev/null 2>&1 || missing="$$missing $${t##*:}"; done; \
	  [ -z "$$missing" ] || echo "note: the multi-host tests skip without$$missing; to run them: apt-get install$$missing" >&2

# pacman_msgs is a wheel of its own (msgs/pyproject.toml: scikit-build-core drives its CMake build), kept in the
# wheelhouse beside the base install's wheels so that pip resolves `pacman-msgs` from there; rebuilt and
# reinstalled when an interface or a build file changes.
$(MSGS_STAMP): $(wildcard msgs/msg/*.msg msgs/srv/*.srv msgs/cmake/*.cmake) msgs/CMakeLists.txt msgs/package.xml msgs/pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip wheel -q --disable-pip-version-check --no-deps -w $(WHEELS) ./msgs
	$(PY) -m pip install -q --disable-pip-version-check --no-deps --force-reinstall $(WHEELS)/pacman_msgs-*.whl
	touch $@

# Reinstall only when the dependency list changes: a second `make setup` is a no-op.
$(STAMP): pyproject.toml tools/00_pacman_ros_localhost.pth | $(MSGS_STAMP)
	$(PY) -m pip wheel -q --disable-pip-version-check --find-links $(WHEELS) -w $(WHEELS) . 'setuptools>=68'
	$(PY) -m pip install -q --disable-pip-version-check --find-links $(WHEELS) -e '.[$(EXTRAS)]'
	cp tools/00_pacman_ros_localhost.pth "$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/"
	touch $@

# ruff (lint and format) and mypy, configured in pyproject.toml; part of `make test`.
lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

# Lint and the suite side by side: mypy's cold run (~40 s) fits in the CPU the suite leaves idle while its
# tests wait on DDS. The suite runs on four workers, a file to each at a time (pyproject.toml's --dist
# loadfile: a launched graph is shared within a file), each worker on a ROS domain of its own
# (tests/conftest.py). Four on two cores: its tests wait on DDS, Ray and child processes much of the time,
# so two workers leave a core idle (docs/benchmarks.md).
TEST_WORKERS ?= 4
test: setup
	@$(MAKE) --no-print-directory -j2 lint suite

suite: setup
	$(PY) -m pytest -n $(TEST_WORKERS)

demo: setup
	$(PY) -m pacman_ros.tools.demo --params params/halfcheetah_vel.yaml --out out/demo

# The benchmarks whose results are in the README, each printing its ratio against a reference measured in
# the same run (about 15 min on 2 cores). The two training-heavy ones run on their own: see the README.
BENCHES := bench_committee.py bench_envs.py bench_sac.py bench_graph.py bench_soak.py
bench: setup
	@set -e; for b in $(BENCHES); do echo "== bench/$$b" >&2; $(PY) bench/$$b; done

clean:
	rm -rf $(VENV) build
