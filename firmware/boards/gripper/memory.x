/* STM32F427IIH6: 2 MiB flash at 0x08000000; SRAM1+2+3 = 192 KiB contiguous at 0x20000000 (the 64 KiB
   CCM at 0x10000000 is not used). The budget checked by the test command: 128 KiB flash, 64 KiB
   static RAM. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 2048K
  RAM   : ORIGIN = 0x20000000, LENGTH = 192K
}
