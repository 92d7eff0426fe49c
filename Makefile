# pr-singularity-monitor: set-up, tests and the main job. See README.md.
# `make demo` and `make test` are the two commands a fresh machine needs; both run `setup` first.

PYTHON ?= python3
VENV := .venv
WITH_ENV := tools/with-env
VENV_STAMP := $(VENV)/.installed
BUILD_STAMP := install/.built
SRC_FILES := $(shell find src -type f -not -path '*/__pycache__/*' -not -name '*.pyc' 2>/dev/null)

.PHONY: setup browser linters test fuzz demo bench lock clean

setup: $(BUILD_STAMP) browser linters

# Headless Chromium + chromedriver for the dashboard's browser tests (Debian packages).
browser:
	@tools/ensure-browser

# cppcheck and xmllint, the programs ament_cppcheck and ament_xmllint run (Debian packages).
linters:
	@tools/ensure-linters

$(VENV_STAMP): requirements.lock tools/repair_ros_wheels.py tools/venv_activation.py
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check --no-deps -r requirements.lock
	$(VENV)/bin/python -m pip check
	$(VENV)/bin/python tools/repair_ros_wheels.py
	$(VENV)/bin/python tools/venv_activation.py $(VENV)
	@touch $@

$(BUILD_STAMP): $(VENV_STAMP) $(SRC_FILES) colcon.meta
	$(WITH_ENV) colcon --log-base build/log build --build-base build --install-base install \
	    --event-handlers console_cohesion- summary+ status-
	@touch $@

test: setup
	$(WITH_ENV) python -m pytest test

fuzz: setup
	FUZZ_SCALE=10 $(WITH_ENV) python -m pytest test/test_failsafe_stateful.py test/test_failsafe.py

demo: setup
	$(WITH_ENV) python -m pr_singularity_monitor demo

bench: setup
	$(WITH_ENV) python -m pr_singularity_monitor bench --json build/bench.json

lock:
	rm -rf build/lock-venv
	$(PYTHON) -m venv build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet -r requirements.in
	build/lock-venv/bin/python tools/freeze_lock.py > requirements.lock
	rm -rf build/lock-venv

clean:
	rm -rf build install log $(VENV)
