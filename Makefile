# The open goniophotometer: `make demo` and `make test` set up everything they need
# (Debian packages where missing, the pinned Python environment, the C builds).

SHELL := /bin/bash
PY_SYS ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
APT_PACKAGES := clang libclang-rt-14-dev gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm chromium libusb-1.0-0
# seconds of fuzzing: `make fuzz` runs long, `make test` runs the same fuzzer briefly
FUZZ_SECONDS ?= 60
FUZZ_SECONDS_TEST ?= 15
# small threaded BLAS calls stall on a loaded 2-core machine (scipy Delaunay.transform: 8 s vs 16 ms)
export OPENBLAS_NUM_THREADS := 1

.PHONY: demo test test-vcan venv sil firmware firmware-tests fuzz fuzz-short pytest deps bench bench-report docs check-docs clean

# --- set-up -------------------------------------------------------------------------------
deps:
	@missing=""; \
	command -v clang >/dev/null || missing="$$missing clang"; \
	ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 || missing="$$missing libclang-rt-14-dev"; \
	command -v arm-none-eabi-gcc >/dev/null || missing="$$missing gcc-arm-none-eabi libnewlib-arm-none-eabi"; \
	command -v qemu-system-arm >/dev/null || missing="$$missing qemu-system-arm"; \
	command -v chromium >/dev/null || missing="$$missing chromium"; \
	ldconfig -p | grep -q 'libusb-1.0.so.0' || missing="$$missing libusb-1.0-0"; \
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

fuzz-short: deps venv
	$(MAKE) -C firmware fuzz-run FUZZ_SECONDS=$(FUZZ_SECONDS_TEST) PYTHON=$(abspath $(PY))

# one worker per core of this machine and CI (2); a file's tests stay on one worker, so
# its module-scoped fixtures are made once
PYTEST_WORKERS ?= 2
pytest: sil
	$(PY) -m pytest -q -n $(PYTEST_WORKERS) --dist loadfile tests

# generated from protocol/gonio.eds and protocol/emcy.toml, committed: `make docs` rewrites them
HOST_NAMES := host/gonio/od_names.py
check-docs: venv
	$(PY) protocol/gen_od.py check-docs docs/protocol.md
	$(PY) protocol/gen_od.py check-py $(HOST_NAMES)

test: deps venv check-docs firmware-tests sil firmware pytest fuzz-short
	@echo "make test: all suites passed"

# SocketCAN on a virtual interface: needs root and a kernel with the vcan module (not CI's,
# whose kernel has no CAN sockets), so it is not part of `make test` (docs/hardware.md)
test-vcan: venv
	@modprobe vcan 2>/dev/null || true
	@ip link show vcan0 >/dev/null 2>&1 || ip link add dev vcan0 type vcan || \
	  { echo "make test-vcan: cannot create vcan0 (root and the vcan kernel module are needed)"; exit 1; }
	ip link set up vcan0
	$(PY) -m pytest -q -p no:cacheprovider tests_vcan

# --- benchmarks --------------------------------------------------------------------------
# `make bench` runs every study (python -m bench.<study> -> bench/results/<name>.json and .png), then
# regenerates docs/benchmarks.md from the JSON files.  A study that fails does not stop the
# others; make bench fails at the end naming it.  BENCH_QUICK=1 passes --quick to every
# study (a smoke run: its figures are not the study's); BENCH_STUDIES picks a subset.
BENCH_STUDIES ?= throughput registration speed_vs_error tau_coverage reduction_scaling sim_speed bsdf_chain incidence_choice slab_solver reliability raytrace
BENCH_QUICK ?=
BENCH_FLAGS := $(if $(filter-out 0 no false,$(BENCH_QUICK)),--quick)

bench: sil
	@failed=""; t_all=$$(date +%s); \
	for s in $(BENCH_STUDIES); do \
	  if [ ! -f bench/$$s.py ]; then \
	    echo "=== bench: bench/$$s.py does not exist"; failed="$$failed $$s(missing)"; continue; \
	  fi; \
	  echo "=== bench: $$s $(BENCH_FLAGS)"; t0=$$(date +%s); \
	  if $(PY) -m bench.$$s $(BENCH_FLAGS); then \
	    echo "=== bench: $$s done in $$(( $$(date +%s) - t0 )) s"; \
	  else \
	    echo "=== bench: $$s FAILED (exit $$?) after $$(( $$(date +%s) - t0 )) s"; failed="$$failed $$s"; \
	  fi; \
	done; \
	$(PY) bench/report.py || failed="$$failed report"; \
	echo "=== bench: $$(( $$(date +%s) - t_all )) s in all"; \
	if [ -n "$$failed" ]; then echo "make bench: failed:$$failed"; exit 1; fi; \
	echo "make bench: every study ran; docs/benchmarks.md regenerated"

# docs/benchmarks.md from the results already in bench/results, without running anything
bench-report: venv
	$(PY) bench/report.py

# --- main job ---------------------------------------------------------------------------
demo: sil
	$(PY) -m gonio.demo

docs: venv
	$(PY) protocol/gen_od.py docs docs/protocol.md
	$(PY) protocol/gen_od.py py $(HOST_NAMES)

clean:
	$(MAKE) -C firmware clean
	rm -rf $(VENV) demo-output
