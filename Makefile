# Everything starts from nothing but Python 3.11+ and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

.PHONY: install test check lint types demo bench clean ros ros2 browser docs

$(BIN)/python:
	$(PYTHON) -c 'import sys; sys.exit("spikenav needs Python >= 3.11") if sys.version_info < (3, 11) else None'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	rm -f $(VENV)/.installed-* && touch $@

install: $(STAMP)

# The full suite (CI's contract) with pytest-xdist; tests that share a fixture or must not run
# beside each other are grouped by tests/conftest.py (loadgroup; the long groups first).
# Two workers more than CPUs (TEST_WORKERS=N to choose): the ROS 1, ROS 2 and browser groups hold a
# worker each for minutes while mostly waiting on real processes, so the CPU-bound tests still get
# every core; each worker more costs only its collection (~10 CPU-s).
CPUS := $(shell nproc 2>/dev/null || echo 2)
TEST_WORKERS ?= $(shell echo $$(( $(CPUS) + 2 )))
XDIST_OPTS := --dist loadgroup --no-loadscope-reorder
test: $(STAMP)
	$(BIN)/python -m pytest -n $(TEST_WORKERS) $(XDIST_OPTS) --durations=25

# Lint and format (ruff, configured in pyproject.toml): the rules, and the formatter's layout checked.
lint: $(STAMP)
	$(BIN)/python -m ruff check src tests tools
	$(BIN)/python -m ruff format --check src tests tools typings

# Types (mypy, configured in pyproject.toml: strict on core, swp, planners, learning and robot; the
# rest with checked bodies). typings/ holds the one stub the project writes (numba's njit).
types: $(STAMP)
	$(BIN)/python -m mypy

# Quick iteration (~2 min): lint, types, then the fast tests
# (not `slow`: no ROS, DDS, browser or sweep stack, none of the tests that take seconds). They are
# CPU-bound, so one worker per CPU (CHECK_WORKERS=N to choose).
CHECK_WORKERS ?= $(CPUS)
check: lint types
	$(BIN)/python -m pytest -n $(CHECK_WORKERS) $(XDIST_OPTS) -m "not slow"

demo: $(STAMP)
	$(BIN)/spikenav demo

bench: $(STAMP)
	$(BIN)/spikenav bench --out bench.json

# The docs site (mkdocs.yml): guides, design pages and the API reference generated from src/,
# built strictly (a broken link or docstring warning fails) into build/site. tests/docs checks it.
docs: $(STAMP)
	DISABLE_MKDOCS_2_WARNING=true NO_MKDOCS_2_WARNING=1 $(BIN)/python -m mkdocs build --strict --site-dir build/site
	@echo "docs: build/site/index.html"

# Debian's chromium for the browser tests of the report and the viewer (tests/report/test_browser*.py),
# driven by Playwright at /usr/bin/chromium. Needs root (CI runs as root); skipped when present.
browser:
	@if [ -x /usr/bin/chromium ]; then echo "chromium present: $$(/usr/bin/chromium --version 2>/dev/null)"; \
	else (apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium) \
	  || { echo "make browser: could not install Debian's chromium (root needed); the browser tests will skip" >&2; exit 1; }; fi

# ROS 1 (Noetic-era) from Debian 12 packages, for `spikenav ros` and tests/ros (needs root).
# They are pure Python for the system's Python 3.11; a .pth file appends the system's
# dist-packages AFTER the venv's own packages, so the venv's numpy & co. still win.
ROS_DEBS := ros-core python3-rospy python3-rosbag python3-genpy python3-genmsg python3-std-msgs \
	python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-visualization-msgs \
	python3-rosgraph python3-rosgraph-msgs python3-roslaunch python3-rosmaster python3-yaml python3-tf2-msgs
APT_GET := apt-get -y -qq -o DPkg::Lock::Timeout=600

ros: $(STAMP)
	@dpkg -s $(ROS_DEBS) >/dev/null 2>&1 || { \
	  [ "$$(id -u)" = 0 ] || { echo "make ros: installing ROS 1 needs root (apt-get install $(ROS_DEBS))" >&2; exit 2; }; \
	  $(APT_GET) update && DEBIAN_FRONTEND=noninteractive $(APT_GET) install --no-install-recommends $(ROS_DEBS); }
	$(BIN)/python -c 'import pathlib, sysconfig; pathlib.Path(sysconfig.get_paths()["purelib"], "zz_spikenav_ros.pth").write_text("/usr/lib/python3/dist-packages\n")'
	$(BIN)/python -c 'import numpy, rospy, genpy, rosbag, sensor_msgs.msg; assert "dist-packages" not in numpy.__file__, numpy.__file__; print("ROS 1 importable from $(VENV): rospy", rospy.__file__)'

# ROS 2 over DDS (`spikenav ros2`, tests/ros2): the cyclonedds binding from PyPI (the `ros2` extra, in
# `test`, so $(STAMP) installs it) and, for the independent peer of the tests, Debian 12's Fast DDS 2.9 and fastddsgen (needs root).
ROS2_DEBS := libfastrtps-dev libfastcdr-dev fastddsgen g++
ros2: $(STAMP)
	@dpkg -s $(ROS2_DEBS) >/dev/null 2>&1 || { \
	  [ "$$(id -u)" = 0 ] || { echo "make ros2: installing Fast DDS needs root (apt-get install $(ROS2_DEBS))" >&2; exit 2; }; \
	  $(APT_GET) update && DEBIAN_FRONTEND=noninteractive $(APT_GET) install --no-install-recommends $(ROS2_DEBS); }
	$(BIN)/python -c 'import cyclonedds.core, rosbags; print("cyclonedds importable from $(VENV), C library", cyclonedds.core.__file__)'
	@command -v fastddsgen >/dev/null && echo "fastddsgen: $$(command -v fastddsgen)"

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache
