/* The C example's board support on mps2-an386 under QEMU: semihosting
 * output and exit, and a stack painter. */
#ifndef FB_C_BOARD_H
#define FB_C_BOARD_H
#include <stdint.h>

/* Writes a NUL-terminated string to the host (semihosting SYS_WRITE0). */
void board_puts(const char *s);
/* Writes an unsigned integer in decimal. */
void board_put_u32(uint32_t v);
/* Writes an f32 exactly, as `<m>p<e>` meaning m * 2^e (m a signed
 * integer): no rounding, so the check compares the very bits. */
void board_put_f32(float v);
/* Ends the QEMU run: status 0 (success) or 1. Does not return. */
void board_exit(int ok) __attribute__((noreturn));
/* Paints the free stack below the caller's frame. */
void board_paint_stack(void);
/* Bytes of stack used below the painting point since the last paint. */
uint32_t board_stack_used(void);
#endif
