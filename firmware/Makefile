# Firmware builds: the object dictionary and the emergency codes generated from
# protocol/gonio.eds and protocol/emcy.toml, the SIL shared library the simulator
# loads, the C unit tests and the fuzz target.
# (The STM32F4 image has its own rules in port/stm32f4.)

PYTHON ?= python3
CC ?= cc
CLANG ?= clang
BUILD := build
GEN := $(BUILD)/gen
EDS := ../protocol/gonio.eds
STREAM := ../protocol/sample_stream.toml
EMCY := ../protocol/emcy.toml
GEN_HDR := $(GEN)/od_gen.h $(GEN)/emcy_gen.h

CORE_SRC := $(wildcard canopen/*.c motion/*.c acq/*.c app/*.c)
CORE_HDR := $(wildcard include/*.h canopen/*.h motion/*.h acq/*.h app/*.h)
INCLUDES := -Iinclude -Icanopen -Imotion -Iacq -Iapp -I$(GEN)
WARN := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wno-missing-field-initializers
CFLAGS ?= -O2 -g
CFLAGS += -std=c11 $(WARN) $(INCLUDES)

SIL_SRC := $(CORE_SRC) $(GEN)/od_gen.c $(wildcard port/sil/*.c)
TEST_SRC := $(CORE_SRC) $(GEN)/od_gen.c $(wildcard tests/*.c)
FUZZ_SRC := $(CORE_SRC) $(GEN)/od_gen.c tests/test_hal.c fuzz/fuzz_dispatch.c

.PHONY: all gen sil tests test fuzz fuzz-run clean
all: sil tests

gen: $(GEN)/od_gen.c
$(GEN)/od_gen.c $(GEN_HDR): $(EDS) $(STREAM) $(EMCY) ../protocol/gen_od.py
	@mkdir -p $(GEN)
	$(PYTHON) ../protocol/gen_od.py c $(GEN)

sil: $(BUILD)/sil/libgonio_sil.so
$(BUILD)/sil/libgonio_sil.so: $(SIL_SRC) $(CORE_HDR) $(wildcard port/sil/*.h) $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Iport/sil -fPIC -shared -fvisibility=hidden -o $@ $(SIL_SRC)

tests: $(BUILD)/tests/test_firmware
$(BUILD)/tests/test_firmware: $(TEST_SRC) $(CORE_HDR) $(wildcard tests/*.h) $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Itests -fsanitize=address,undefined -fno-omit-frame-pointer -o $@ $(TEST_SRC) -lm

# Runs the C unit tests from the repository root so they find protocol/vectors.
test: tests
	cd .. && firmware/$(BUILD)/tests/test_firmware

fuzz: $(BUILD)/fuzz/fuzz_dispatch
$(BUILD)/fuzz/fuzz_dispatch: $(FUZZ_SRC) $(CORE_HDR) $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(CLANG) -std=c11 -O1 -g $(INCLUDES) -Itests -fsanitize=fuzzer,address,undefined \
	    -fno-sanitize-recover=undefined -o $@ $(FUZZ_SRC)

FUZZ_SECONDS ?= 60
fuzz-run: fuzz
	@mkdir -p $(BUILD)/fuzz/corpus
	$(BUILD)/fuzz/fuzz_dispatch -max_total_time=$(FUZZ_SECONDS) -max_len=1024 \
	    $(BUILD)/fuzz/corpus fuzz/seeds

clean:
	rm -rf $(BUILD)

include port/stm32f4/stm32f4.mk
