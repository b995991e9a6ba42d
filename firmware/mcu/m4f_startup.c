/* SPDX-License-Identifier: MIT */
/*
 * m4f_startup.c - minimal Cortex-M4F startup for the size check image (firmware/mcu/m4f_main.c): vector table,
 * copy .data, zero .bss, enable the FPU (CPACR CP10/CP11 full access, ARMv7-M ARM B3.2.20), call main. No OS, no libc start.
 */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void Reset_Handler(void);
void Default_Handler(void);

void Default_Handler(void)
{
    for (;;) {
    }
}

void Reset_Handler(void)
{
    uint32_t *src = &_sidata, *dst;
    for (dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20; /* SCB->CPACR: CP10, CP11 full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    (void)main();
    for (;;) {
    }
}

/* Cortex-M core exceptions (ARMv7-M ARM B1.5.2); no peripheral interrupts are used. */
__attribute__((section(".isr_vector"), used)) void (*const m4f_vectors[16])(void) = {
    (void (*)(void))(uintptr_t)&_estack, Reset_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler,
    Default_Handler};
