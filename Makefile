# Foothold: `make demo` runs the main job, `make test` runs the whole suite.
# Both set up what they need on first use (.venv from requirements.lock, colcon build);
# later runs only rebuild what changed.

SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
STAMPS := .stamps
WS := ros2_ws
IN_ENV := source ./env.sh &&

# Only what changes the colcon install: package manifests, build files, interfaces, and the
# folder of the ament_cmake Python module (its files are symlinked one by one, so adding or
# removing one needs a build; editing one does not).
BUILD_INPUTS := $(shell find $(WS)/src -name package.xml -o -name setup.py -o -name setup.cfg \
	-o -name CMakeLists.txt -o -name '*.cmake' -o -name '*.msg' -o -name '*.srv' \
	-o -type d -name foothold_msgs_py)

.PHONY: demo test test-fast lint setup clean-build

demo: setup
	$(IN_ENV) foothold demo

test: setup lint
	$(IN_ENV) python -m pytest

# The pure-Python lane: no ROS graph, nothing slow (aim: under a minute on 2 cores).
test-fast: setup lint
	$(IN_ENV) python -m pytest -m 'not graph and not slow' -q

# Lint and format style (ruff.toml: single quotes, 99 columns), checked, never rewritten here.
lint: $(STAMPS)/venv
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

setup: $(STAMPS)/build

$(STAMPS)/venv: requirements.lock process_supervisor/pyproject.toml
	@echo '== setting up $(VENV) (first run only; about a minute)'
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade 'pip==26.3'
	$(VENV)/bin/python -m pip install --quiet -r requirements.lock
	$(VENV)/bin/python -m pip install --quiet --no-deps -e process_supervisor
	@mkdir -p $(STAMPS) && touch $@

$(STAMPS)/build: $(STAMPS)/venv $(BUILD_INPUTS)
	@echo '== colcon build of $(WS)'
	source $(VENV)/bin/activate && export AMENT_PREFIX_PATH=$$VIRTUAL_ENV CMAKE_PREFIX_PATH=$$VIRTUAL_ENV \
		&& cd $(WS) && colcon build --symlink-install --event-handlers console_cohesion- summary+ \
		> ../$(STAMPS)/colcon.log 2>&1 || { tail -50 ../$(STAMPS)/colcon.log; exit 1; }
	@touch $@

clean-build:
	rm -rf $(WS)/build $(WS)/install $(WS)/log $(STAMPS)/build
