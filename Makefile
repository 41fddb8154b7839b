# Two entry points for a fresh machine: `make demo` (set up + run the pipeline) and `make test`.
PY ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
APT_PACKAGES := espeak-ng libespeak-ng1 ffmpeg chromium chromium-driver mesa-vulkan-drivers xvfb xauth

.PHONY: setup system venv demo test clean

setup: system venv

# System packages, only when one is missing (we run as root; CI and fresh machines lack them).
system:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing system packages:$$missing"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing) >/dev/null \
	  || { echo "apt-get failed for:$$missing" >&2; exit 1; }; \
	fi

$(BIN)/python:
	@command -v $(PY) >/dev/null 2>&1 || { echo "need $(PY)"; exit 1; }
	$(PY) -m venv $(VENV)

venv: $(BIN)/python
	@$(BIN)/python -c "import tgt_dataset, torch, transformers, rerun, ray, orjson, statsmodels" 2>/dev/null || { \
	  $(BIN)/pip install -q --upgrade pip && \
	  $(BIN)/pip install -q -r requirements.txt && \
	  $(BIN)/pip install -q --no-deps -e . ; }

demo: setup
	$(BIN)/tgt demo

test: setup
	$(BIN)/python -m pytest -q

clean:
	rm -rf tgt-work .pytest_cache
