# stm32f4.mk -- the STM32F4 image, included by firmware/Makefile.
#
#   make firmware   builds build/stm32f4/gonio-fw.{elf,bin,hex} with arm-none-eabi-gcc
#                   from the same core sources as the SIL build, prints the size and
#                   fails if flash or RAM exceed the budget below.

ARM_PREFIX ?= arm-none-eabi-
ARM_CC := $(ARM_PREFIX)gcc
ARM_OBJCOPY := $(ARM_PREFIX)objcopy
ARM_SIZE := $(ARM_PREFIX)size
FLASH_BUDGET := 65536
RAM_BUDGET := 32768

STM32_DIR := port/stm32f4
STM32_BUILD := $(BUILD)/stm32f4
STM32_SRC := $(CORE_SRC) $(GEN)/od_gen.c $(wildcard $(STM32_DIR)/*.c)
STM32_OBJ := $(patsubst %.c,$(STM32_BUILD)/obj/%.o,$(subst $(GEN)/,gen/,$(STM32_SRC)))
STM32_ELF := $(STM32_BUILD)/gonio-fw.elf
STM32_ARCH := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
STM32_CFLAGS := -std=c11 $(WARN) $(INCLUDES) -I$(STM32_DIR) $(STM32_ARCH) -Os -g \
    -ffunction-sections -fdata-sections -fno-common -MMD -MP
STM32_LDFLAGS := $(STM32_ARCH) -nostartfiles --specs=nano.specs -T$(STM32_DIR)/gonio-fw.ld \
    -Wl,--gc-sections -Wl,-Map=$(STM32_BUILD)/gonio-fw.map -Wl,--no-warn-rwx-segments

.PHONY: firmware firmware-toolchain
firmware: firmware-toolchain $(STM32_BUILD)/gonio-fw.bin $(STM32_BUILD)/gonio-fw.hex
	@$(ARM_SIZE) $(STM32_ELF)
	@$(ARM_SIZE) $(STM32_ELF) | awk -v fb=$(FLASH_BUDGET) -v rb=$(RAM_BUDGET) 'NR == 2 { \
	    flash = $$1 + $$2; ram = $$2 + $$3; \
	    printf "gonio-fw: flash %d of %d bytes (%.1f %%), RAM %d of %d bytes (%.1f %%, 4096 of it stack)\n", \
	        flash, fb, 100 * flash / fb, ram, rb, 100 * ram / rb; \
	    if (flash > fb || ram > rb) { print "gonio-fw: over the 64 KiB flash / 32 KiB RAM budget" > "/dev/stderr"; exit 1 } }'

firmware-toolchain:
	@command -v $(ARM_CC) >/dev/null || { echo "$(ARM_CC) not found: install the Debian packages gcc-arm-none-eabi and libnewlib-arm-none-eabi (make deps)" >&2; exit 1; }

$(STM32_BUILD)/obj/gen/%.o: $(GEN)/%.c $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(STM32_CFLAGS) -c -o $@ $<

$(STM32_BUILD)/obj/%.o: %.c $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(STM32_CFLAGS) -c -o $@ $<

$(STM32_ELF): $(STM32_OBJ) $(STM32_DIR)/gonio-fw.ld
	$(ARM_CC) $(STM32_LDFLAGS) -o $@ $(STM32_OBJ)

$(STM32_BUILD)/gonio-fw.bin: $(STM32_ELF)
	$(ARM_OBJCOPY) -O binary $< $@

$(STM32_BUILD)/gonio-fw.hex: $(STM32_ELF)
	$(ARM_OBJCOPY) -O ihex $< $@

-include $(STM32_OBJ:.o=.d)
