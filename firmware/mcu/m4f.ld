/* firmware/mcu/m4f.ld - memory map of a generic Cortex-M4F part for the size check (e.g. STM32F405: 1 MiB flash at
 * 0x08000000, 128 KiB SRAM at 0x20000000; RM0090 section 2.3). Only used by scripts/cross.sh. */
ENTRY(Reset_Handler)
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
_stack_size = 0x1000; /* 4 KiB, reserved in .stack so the RAM figure includes it */
SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
    .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : { . = ALIGN(4); _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
    .bss (NOLOAD) : { . = ALIGN(4); _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
    .stack (NOLOAD) : { . = ALIGN(8); . = . + _stack_size; _estack = .; } > RAM
    end = _ebss; _end = _ebss; /* heap start for newlib's nosys _sbrk (unused: the core has no heap) */
}
