# Face Rig Workbench: `make demo` (set up + run the sample pipeline), `make test` (set up + run the tests).
SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-$(shell cat pyproject.toml | (sha1sum 2>/dev/null || shasum) | cut -c1-12)

.PHONY: setup demo test bench sysdeps browser sample clean peer-mediapipe

setup: $(STAMP)

# Open3D's Linux wheels link the system library libusb-1.0.so.0.
sysdeps:
	@if ! /sbin/ldconfig -p 2>/dev/null | grep -q 'libusb-1\.0\.so\.0'; then \
	  if command -v apt-get >/dev/null && [ "$$(id -u)" = 0 ]; then \
	    echo "installing libusb-1.0-0 (needed by Open3D)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes apt-get install -y -qq libusb-1.0-0 >/dev/null; \
	  elif command -v apt-get >/dev/null && command -v sudo >/dev/null && sudo -n true 2>/dev/null; then \
	    echo "installing libusb-1.0-0 (needed by Open3D)"; \
	    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes apt-get install -y -qq libusb-1.0-0 >/dev/null; \
	  else \
	    echo "Open3D needs the system library libusb-1.0.so.0. Run: sudo apt-get install libusb-1.0-0  (Fedora: sudo dnf install libusb1), then make again." >&2; \
	    exit 1; \
	  fi; \
	fi

$(STAMP): pyproject.toml | sysdeps
	@test -n "$(PYTHON)" || { echo "Python 3.11 is required (python3.11 not found)" >&2; exit 1; }
	@echo "setting up $(VENV) (the package, its dependencies and the detect extra; log: $(VENV)/install.log)"
	@$(PYTHON) -m venv $(VENV)
	@{ $(BIN)/python -m pip install --upgrade pip && $(BIN)/python -m pip install -e '.[dev,detect]'; } > $(VENV)/install.log 2>&1 \
	  || { tail -n 40 $(VENV)/install.log >&2; echo "setup failed: the whole log is $(VENV)/install.log" >&2; exit 1; }
	@rm -f $(VENV)/.installed-*
	@touch $@

demo: setup
	$(BIN)/workbench run pipelines/sample.yaml

# Test-only tools from the npm registry: the Khronos glTF validator.
GLTF_VALIDATOR := $(VENV)/npm/node_modules/gltf-validator/package.json
$(GLTF_VALIDATOR):
	@if command -v npm >/dev/null; then \
	  npm install --silent --no-audit --no-fund --prefix $(VENV)/npm gltf-validator@2.0.0-dev.3.10; \
	else echo "npm not found: the glTF validator tests will be skipped" >&2; fi

# Test-only browser: Debian's chromium renders report.html headless in the tests.
browser:
	@if ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then \
	  if command -v apt-get >/dev/null && [ "$$(id -u)" = 0 ]; then \
	    echo "installing chromium (the report test renders report.html in it)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes apt-get install -y -qq chromium >/dev/null; \
	  elif command -v apt-get >/dev/null && command -v sudo >/dev/null && sudo -n true 2>/dev/null; then \
	    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium not found and cannot be installed here: the report rendering test will be skipped" >&2; fi; \
	fi

# Test-only client: Blender as a Python module (bpy, which pins numpy < 2, so in its own venv);
# tests/commands/test_blender.py imports the exported .glb in it. Where bpy cannot be installed
# (no Python 3.11, no network), the test is skipped with the reason.
BLENDER_VENV := .venv-blender
$(BLENDER_VENV)/.installed:
	@{ $(PYTHON) -m venv $(BLENDER_VENV) && $(BLENDER_VENV)/bin/python -m pip install --quiet bpy==5.0.1; } > $(BLENDER_VENV).log 2>&1 \
	  && touch $@ || echo "bpy could not be installed (see $(BLENDER_VENV).log): the Blender test will be skipped" >&2

# The suite in TEST_WORKERS processes (pytest-xdist); each test is single-threaded (OPENBLAS_NUM_THREADS=1).
TEST_WORKERS ?= 2
test: setup $(GLTF_VALIDATOR) browser $(BLENDER_VENV)/.installed
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist worksteal

bench: setup
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.run

# Benchmark-only peer: MediaPipe in its own venv (it replaces the headless OpenCV, so never in .venv);
# benchmarks/bench_detect.py finds it there.
MP_VENV := .venv-mediapipe
peer-mediapipe: $(MP_VENV)/.installed
$(MP_VENV)/.installed:
	$(PYTHON) -m venv $(MP_VENV)
	$(MP_VENV)/bin/python -m pip install --quiet mediapipe==0.10.14
	@touch $@

# Regenerate the shipped sample rig from its seed (byte-identical to the committed one).
sample: setup
	$(BIN)/workbench synth sample_rigs/synthetic_3cam --subject-seed 1 --force

clean:
	rm -rf $(VENV) $(MP_VENV) $(BLENDER_VENV) $(BLENDER_VENV).log runs
