/* mps2-an386 for the C example: FLASH = ZBT SSRAM1 at 0x0, RAM = ZBT
 * SSRAM2/3 at 0x20000000 (the lengths of ../memory.x). The stack is the top
 * 8 KiB of RAM, [_stack_bottom, _stack_top), painted by the example to
 * measure it. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
ENTRY(reset_handler)
SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : { *(.text .text.*) } > FLASH
  .rodata : { *(.rodata .rodata.*) } > FLASH
  .data : {
    _data_start = .;
    *(.data .data.*)
    _data_end = .;
  } > RAM AT > FLASH
  _data_load = LOADADDR(.data);
  .bss (NOLOAD) : {
    _bss_start = .;
    *(.bss .bss.* COMMON)
    _bss_end = .;
  } > RAM
  _stack_top = ORIGIN(RAM) + LENGTH(RAM);
  _stack_bottom = _stack_top - 8K;
  ASSERT(_bss_end <= _stack_bottom, "static RAM overlaps the 8 KiB stack")
  /DISCARD/ : { *(.ARM.exidx .ARM.exidx.* .ARM.extab .ARM.extab.*) }
}
