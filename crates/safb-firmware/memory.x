/* MPS2 AN386 (Cortex-M4, QEMU): 4 MiB SSRAM1 at 0 holds the code,
   4 MiB SSRAM2 at 0x20000000 the data. A real STM32F4 would have
   FLASH 0x08000000 (1M) and RAM 0x20000000 (128K) here instead. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
