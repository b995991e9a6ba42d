/* SPDX-License-Identifier: MIT */
/*
 * tests/mcu/semihost_startup.c - start-up for Orient's test programs on QEMU mps2-an386 (tests/mcu/mps2_an386.ld):
 * the Cortex-M vector table, a reset handler that enables the FPU (CPACR CP10/CP11 full access, ARMv7-M ARM
 * B3.2.20) before any floating-point instruction and then enters newlib's crt0 (_start, from --specs=rdimon.specs:
 * .bss, heap, argc/argv from the semihosting command line, main, exit(status) through semihosting), and fault
 * handlers that report the fault and end the run with a failure instead of hanging until a timeout.
 */
#include <stdint.h>

extern uint32_t __stack;
void _start(void);
void Reset_Handler(void);
void Fault_Handler(void);

void Reset_Handler(void)
{
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20; /* SCB->CPACR */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _start();
    for (;;) {
    }
}

/* Semihosting (ARM DUI 0471 / the Arm semihosting spec 2.0): SYS_WRITE0 = 0x04 prints a NUL-terminated string,
 * SYS_EXIT = 0x18 with ADP_Stopped_RunTimeErrorUnknown (0x20023) ends QEMU with a non-zero status. */
static void semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
}

void Fault_Handler(void)
{
    uint32_t ipsr;
    char msg[] = "tests/mcu: fault (exception 0x00) - the test crashed on the MCU\n";
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    msg[30] = "0123456789abcdef"[(ipsr >> 4) & 0xFu];
    msg[31] = "0123456789abcdef"[ipsr & 0xFu];
    semihost(0x04u, msg);
    semihost(0x18u, (const void *)(uintptr_t)0x20023u);
    for (;;) {
    }
}

/* Cortex-M core exceptions (ARMv7-M ARM B1.5.2): initial SP, reset, NMI, HardFault, MemManage, BusFault,
 * UsageFault, reserved x4, SVCall, DebugMonitor, reserved, PendSV, SysTick. */
__attribute__((section(".isr_vector"), used)) void (*const semihost_vectors[16])(void) = {
    (void (*)(void))(uintptr_t)&__stack, Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, 0, 0, 0, 0, Fault_Handler, Fault_Handler, 0, Fault_Handler, Fault_Handler};
