/* SPDX-License-Identifier: MIT */
/*
 * tests/mcu/mps2_an386.ld - memory map for running Orient's tests on QEMU's mps2-an386 (ARM's AN386 FPGA image:
 * a Cortex-M4 with FPU; QEMU hw/arm/mps2.c): 4 MiB ZBT SSRAM1 at 0x00000000 (code, vector table at 0), 4 MiB
 * SSRAM2/3 at 0x20000000 (data, heap, stack). QEMU's ELF loader writes .data at its run address, so nothing is
 * copied at start; newlib's crt0 (--specs=rdimon.specs) zeroes .bss, sets up the heap and calls main.
 */
ENTRY(Reset_Handler)
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
_stack_size = 0x10000; /* 64 KiB: the tests keep sizable structs on the stack */
SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > CODE
    .text : { *(.text*) KEEP(*(.init)) KEEP(*(.fini)) *(.rodata*) . = ALIGN(4); } > CODE
    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
    .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > CODE
    .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array*));
                       PROVIDE_HIDDEN(__preinit_array_end = .); } > CODE
    .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*));
                    PROVIDE_HIDDEN(__init_array_end = .); } > CODE
    .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array*));
                    PROVIDE_HIDDEN(__fini_array_end = .); } > CODE
    .data : { . = ALIGN(4); *(.data*) . = ALIGN(4); } > RAM
    .bss (NOLOAD) : { . = ALIGN(4); __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end__ = .; } > RAM
    end = .; _end = .; __end__ = .; /* heap start (newlib _sbrk) */
    __stack = ORIGIN(RAM) + LENGTH(RAM);
    __StackTop = __stack;
    __heap_limit = __stack - _stack_size;
    ASSERT(end <= __heap_limit, "tests/mcu: .data + .bss do not fit below the stack")
}
