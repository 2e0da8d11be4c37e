/* MPS2 AN386 (Cortex-M4, QEMU): SSRAM1 at 0 (4 MiB) holds the code, SSRAM2
   at 0x20000000 the data; RAM is cut to 128 KiB, an STM32F405's main SRAM.
   On an STM32F4: FLASH : ORIGIN = 0x08000000, LENGTH = 1M (and RAM as here). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
