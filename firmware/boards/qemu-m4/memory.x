/* MPS2 AN386 (QEMU mps2-an386): 4 MiB ZBT SSRAM1 at 0x0 holds the image, 4 MiB at 0x20000000 is RAM.
   The budget checked by the test command is far below: 128 KiB flash, 64 KiB static RAM. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM   : ORIGIN = 0x20000000, LENGTH = 4096K
}
