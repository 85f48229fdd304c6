/* Board support of the C example (see board.h): the vector table, reset
 * (copy .data, zero .bss, enable the FPU, run main), semihosting and the
 * stack painter. Freestanding: no libc. */
#include "board.h"

extern uint32_t _data_start, _data_end, _data_load, _bss_start, _bss_end;
extern uint32_t _stack_top, _stack_bottom;
int main(void);

static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void board_puts(const char *s) { semihost(0x04, s); }

void board_put_u32(uint32_t v)
{
    char buf[11];
    int i = 10;
    buf[i] = 0;
    do {
        buf[--i] = (char)('0' + v % 10);
        v /= 10;
    } while (v != 0);
    board_puts(&buf[i]);
}

void board_put_f32(float v)
{
    union { float f; uint32_t u; } b = { v };
    uint32_t e = (b.u >> 23) & 0xffu, m = b.u & 0x7fffffu;
    if (e == 0xffu) {
        board_puts(m ? "NaN" : ((b.u >> 31) ? "-inf" : "inf"));
        return;
    }
    int32_t ex = e ? (int32_t)e - 150 : -149;
    if (e) m |= 0x800000u;
    if (b.u >> 31) board_puts("-");
    board_put_u32(m);
    board_puts("p");
    if (ex < 0) {
        board_puts("-");
        board_put_u32((uint32_t)(-ex));
    } else {
        board_put_u32((uint32_t)ex);
    }
}

void board_exit(int ok)
{
    /* SYS_EXIT with ADP_Stopped_ApplicationExit (QEMU exits 0) or
     * ADP_Stopped_RunTimeErrorUnknown (QEMU exits 1). */
    semihost(0x18, (const void *)(ok ? 0x20026u : 0x20023u));
    for (;;) {
    }
}

static uint32_t *painted_from;
#define PAINT 0xfb5ac0deu

void board_paint_stack(void)
{
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    painted_from = sp - 16; /* 64 bytes of margin below this frame */
    for (uint32_t *p = &_stack_bottom; p < painted_from; p++) *p = PAINT;
}

uint32_t board_stack_used(void)
{
    uint32_t *p = &_stack_bottom;
    while (p < painted_from && *p == PAINT) p++;
    return (uint32_t)((painted_from - p) * 4);
}

static void fault(void)
{
    board_puts("HARDFAULT\n");
    board_exit(0);
}

void reset_handler(void)
{
    uint32_t *s = &_data_load, *d = &_data_start;
    while (d < &_data_end) *d++ = *s++;
    for (d = &_bss_start; d < &_bss_end; d++) *d = 0;
    /* CPACR: full access to CP10 and CP11 (the FPU) before any float op. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    board_exit(main() == 0);
}

__attribute__((section(".vectors"), used)) static const void *const vectors[16] = {
    &_stack_top, (void *)reset_handler, (void *)fault, (void *)fault,
    (void *)fault, (void *)fault, (void *)fault, 0, 0, 0, 0,
    (void *)fault, (void *)fault, 0, (void *)fault, (void *)fault,
};
