/* gonio-fw.ld -- memory layout of the STM32F405RG image.
 *
 * The regions are the chip's (1 MiB flash, 128 KiB SRAM1+2; the 64 KiB CCM RAM
 * is left unused because QEMU's netduinoplus2 does not map it).  The project's
 * budget (64 KiB flash, 32 KiB RAM) is checked after linking by the Makefile
 * (port/stm32f4/stm32f4.mk), so a build over budget still links and shows by
 * how much.  The main stack is a fixed reservation inside RAM, counted in the
 * RAM figure, with the initial stack pointer at its top. */
ENTRY(Reset_Handler)

STACK_SIZE = 4K;

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

SECTIONS
{
    .isr_vector : ALIGN(512)
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .text :
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx :
    {
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    } > FLASH

    _sidata = LOADADDR(.data);
    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    .stack (NOLOAD) : ALIGN(8)
    {
        _sstack = .;
        . += STACK_SIZE;
        _estack = .;
    } > RAM

}
