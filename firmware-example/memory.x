/* QEMU mps2-an386 (ARM MPS2 AN386, Cortex-M4), from QEMU's hw/arm/mps2.c:
 *   0x0000_0000 .. 0x003F_FFFF  ZBT SSRAM1 (4 MiB): the image and the vector
 *                               table are loaded here (stands in for flash)
 *   0x2000_0000 .. 0x203F_FFFF  ZBT SSRAM2&3 (4 MiB): data, bss and stack
 * We use far less than that and keep the regions the size of a modest
 * Cortex-M4F part so that an overflow would show up as a link error. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
