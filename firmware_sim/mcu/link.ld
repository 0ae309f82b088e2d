/*
 * link.ld -- memory map for QEMU's mps2-an386 (Cortex-M4F), sized like a
 * typical 168 MHz Cortex-M4F part (1 MiB flash, 128 KiB SRAM) so that the
 * link itself enforces a realistic budget.  On the emulator "FLASH" is the
 * board's SSRAM1 at 0x00000000 (the ELF is loaded there, vectors at 0) and
 * RAM is SSRAM2 at 0x20000000.
 */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 8K;

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx*) } > FLASH

    __etext = .;

    .data : AT(__etext)
    {
        . = ALIGN(4);
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM

    .bss (NOLOAD) :
    {
        . = ALIGN(4);
        __bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        __bss_end = .;
    } > RAM

    .stack (NOLOAD) :
    {
        . = ALIGN(8);
        __stack_limit = .;
        . = . + STACK_SIZE;
        . = ALIGN(8);
        __stack_top = .;
    } > RAM

    /DISCARD/ : { *(.comment) *(.ARM.attributes.discard) }
}
