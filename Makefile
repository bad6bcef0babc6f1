# Two commands for a fresh machine: `make demo` and `make test`.
# Both go through `make build` (venv + colcon install); a second run only redoes what changed.

SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
PYTHON ?= python3
VENV := .venv
WS := ros_ws
STAMP_VENV := $(VENV)/.requirements.stamp
STAMP_BUILD := $(WS)/install/.build.stamp
# What colcon has to re-run for: package manifests, entry points and installed data files.
# Python sources are symlinked (--symlink-install), so editing them needs no rebuild.
# Interface packages (ament_cmake) rebuild when a definition or their CMakeLists changes.
OVERLAY := pypi_overlay
PKG_INPUTS := $(wildcard $(WS)/src/*/package.xml $(WS)/src/*/setup.py $(WS)/src/*/setup.cfg $(WS)/src/*/CMakeLists.txt) \
              $(wildcard $(OVERLAY)/*/package.xml $(OVERLAY)/*/CMakeLists.txt) \
              $(shell find $(WS)/src/*/config $(WS)/src/*/launch $(WS)/src/*/worlds $(WS)/src/*/scenarios \
                           $(WS)/src/*/msg $(WS)/src/*/srv $(WS)/src/*/action \
                           $(OVERLAY)/*/msg $(OVERLAY)/*/srv $(OVERLAY)/*/action -type f 2>/dev/null)
PYTEST_ARGS ?=

.PHONY: build venv test test-fast lint demo bench clean distclean
# The independent Foxglove WebSocket client of the live-view test and benchmark (npm, pinned by
# its package-lock.json); without npm those two say so and skip.
WS_CLIENT := test/ws_client
WS_CLIENT_STAMP := $(WS_CLIENT)/node_modules/.package-lock.json

build: $(STAMP_BUILD)

venv: $(STAMP_VENV)

$(STAMP_VENV): requirements.txt
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.txt 2>&1 | { grep -v '^WARNING: Location' || true; }
	$(VENV)/bin/python -c "import rclpy, mcap, control, scipy, rosbags" # fail loudly if the install did not work
	$(VENV)/bin/python tools/fix_wheel_cmake_paths.py $(VENV)
	@touch $@

# Standard interfaces that the PyPI wheels lack (tf2_msgs) are built from pypi_overlay/ only when
# the environment does not already provide them; a stock ROS 2 system never sees that folder.
$(STAMP_BUILD): $(STAMP_VENV) $(PKG_INPUTS)
	source $(VENV)/bin/activate && export AMENT_PREFIX_PATH="$(CURDIR)/$(VENV)" CMAKE_PREFIX_PATH="$(CURDIR)/$(VENV)" && \
	  overlay=$$($(VENV)/bin/python -c "import tf2_msgs" 2>/dev/null || echo ../$(OVERLAY)) && \
	  cd $(WS) && flock /tmp/adaptive_nav_colcon.lock \
	  colcon --log-base log build --symlink-install --merge-install --base-paths src $$overlay \
	    --event-handlers console_cohesion- summary+ 2>&1 | tail -n 5
	@touch $@

$(WS_CLIENT_STAMP): $(WS_CLIENT)/package-lock.json
	@if command -v npm >/dev/null; then cd $(WS_CLIENT) && npm ci --no-audit --no-fund --loglevel=error; \
	  else echo "npm not found: the live-view client test will be skipped"; fi

# Lint (ruff: E, W, F, B), format check (ruff format) and types (mypy, from the venv so rclpy's
# own types are seen); configuration in ruff.toml and mypy.ini. All three run, then it fails if any did.
lint: build
	@status=0; \
	  $(VENV)/bin/ruff check . || status=1; \
	  $(VENV)/bin/ruff format --check --output-format concise . || { echo "ruff format: run $(VENV)/bin/ruff format ."; status=1; }; \
	  ./tools/with_env $(VENV)/bin/mypy || status=1; \
	  exit $$status

# The whole suite: lint first, then core unit tests, node tests in the launch harness, graph tests.
test: lint build $(WS_CLIENT_STAMP)
	./tools/with_env $(VENV)/bin/python -m pytest $(PYTEST_ARGS)

# Without the slow end-to-end tests.
test-fast: build $(WS_CLIENT_STAMP)
	./tools/with_env $(VENV)/bin/python -m pytest -m "not slow" $(PYTEST_ARGS)

demo: build
	./tools/with_env $(VENV)/bin/python tools/demo.py

# Benchmarks print figures and ratios against a baseline measured in the same run.
bench: build $(WS_CLIENT_STAMP)
	@for b in ros_ws/src/*/benchmarks/bench_*.py; do echo "== $$b"; ./tools/with_env $(VENV)/bin/python $$b || exit 1; done

clean:
	rm -rf $(WS)/build $(WS)/install $(WS)/log

distclean: clean
	rm -rf $(VENV)
