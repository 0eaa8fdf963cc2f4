# The open goniophotometer: `make demo` and `make test` set up everything they need
# (Debian packages where missing, the pinned Python environment, the C builds).

SHELL := /bin/bash
PY_SYS ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
APT_PACKAGES := clang libclang-rt-14-dev gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
FUZZ_SECONDS ?= 60
# small threaded BLAS calls stall on a loaded 2-core machine (scipy Delaunay.transform: 8 s vs 16 ms)
export OPENBLAS_NUM_THREADS := 1

.PHONY: demo test venv sil firmware firmware-tests fuzz pytest deps bench docs check-docs clean

# --- set-up -------------------------------------------------------------------------------
deps:
	@missing=""; \
	command -v clang >/dev/null || missing="$$missing clang"; \
	ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 || missing="$$missing libclang-rt-14-dev"; \
	command -v arm-none-eabi-gcc >/dev/null || missing="$$missing gcc-arm-none-eabi libnewlib-arm-none-eabi"; \
	command -v qemu-system-arm >/dev/null || missing="$$missing qemu-system-arm"; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q $(APT_PACKAGES); \
	fi

$(STAMP): requirements.lock host/pyproject.toml sim/pyproject.toml
	$(PY_SYS) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip==25.3
	$(VENV)/bin/pip install -q -r requirements.lock
	$(VENV)/bin/pip install -q --no-deps --no-build-isolation -e host -e sim
	touch $@

venv: $(STAMP)

sil: venv
	$(MAKE) -C firmware sil PYTHON=$(abspath $(PY))

# STM32F4 image (arm-none-eabi-gcc); prints its size, fails over the flash/RAM budget
firmware: deps
	$(MAKE) -C firmware firmware

# --- tests -------------------------------------------------------------------------------
firmware-tests: venv
	$(MAKE) -C firmware test PYTHON=$(abspath $(PY))

fuzz: deps venv
	$(MAKE) -C firmware fuzz-run FUZZ_SECONDS=$(FUZZ_SECONDS) PYTHON=$(abspath $(PY))

pytest: sil
	$(PY) -m pytest -q tests

check-docs: venv
	$(PY) protocol/gen_od.py check-docs docs/protocol.md

test: deps venv check-docs firmware-tests sil firmware pytest fuzz
	@echo "make test: all suites passed"

# --- main job ---------------------------------------------------------------------------
demo: sil
	$(PY) -m gonio.demo

docs: venv
	$(PY) protocol/gen_od.py docs docs/protocol.md

clean:
	$(MAKE) -C firmware clean
	rm -rf $(VENV) demo-output
