/*
 * transport_uart.c -- byte stream over the CMSDK APB UART0 of mps2-an386
 * (0x40004000, RX interrupt = IRQ 0): the shape of a real port's driver.
 *
 * Receive: WFI until the RX interrupt is pending.  Interrupts stay masked
 * (PRIMASK = 1): a pending, enabled interrupt wakes WFI without being taken,
 * so no ISR and no shared buffer are needed in this lockstep loop.  A port
 * with a periodic timer interrupt would move the byte collection into the
 * UART ISR (or DMA) and the servo step into the timer ISR instead.
 * Transmit: poll TX-full, write DATA.
 */
#include "fw.h"

const uint8_t tr_id = 2u;

#define UART0_BASE 0x40004000u
#define UART_DATA      (*(volatile uint32_t *)(UART0_BASE + 0x00u))
#define UART_STATE     (*(volatile uint32_t *)(UART0_BASE + 0x04u))
#define UART_CTRL      (*(volatile uint32_t *)(UART0_BASE + 0x08u))
#define UART_INTSTATUS (*(volatile uint32_t *)(UART0_BASE + 0x0Cu))
#define UART_BAUDDIV   (*(volatile uint32_t *)(UART0_BASE + 0x10u))
#define STATE_TXFULL 0x1u
#define STATE_RXFULL 0x2u
#define CTRL_TXEN    0x1u
#define CTRL_RXEN    0x2u
#define CTRL_RXINTEN 0x8u
#define INT_RX       0x2u
#define UART0_RX_IRQ 0u
#define NVIC_ISER0 (*(volatile uint32_t *)0xE000E100u)
#define NVIC_ICPR0 (*(volatile uint32_t *)0xE000E280u)

void tr_init(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
    UART_BAUDDIV = 16u;                       /* the model needs >= 16 */
    UART_CTRL = CTRL_TXEN | CTRL_RXEN | CTRL_RXINTEN;
    /* A DATA read is what tells the emulated UART's backend to poll its input
     * again (QEMU's cmsdk-apb-uart calls qemu_chr_fe_accept_input only there,
     * not on the RX-enable write): without it, bytes sent before the first
     * read could sit in the host pipe forever. */
    (void)UART_DATA;
    NVIC_ICPR0 = 1u << UART0_RX_IRQ;
    NVIC_ISER0 = 1u << UART0_RX_IRQ;
}

uint32_t tr_read(uint8_t *buf, uint32_t max)
{
    uint32_t n = 0u;
    for (;;) {
        while (n < max && (UART_STATE & STATE_RXFULL)) buf[n++] = (uint8_t)UART_DATA;
        if (n) return n;
        UART_INTSTATUS = INT_RX;                /* write-1-to-clear */
        NVIC_ICPR0 = 1u << UART0_RX_IRQ;
        if (UART_STATE & STATE_RXFULL) continue;  /* arrived meanwhile */
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
}

void tr_write(const uint8_t *buf, uint32_t n)
{
    while (n--) {
        while (UART_STATE & STATE_TXFULL) { }
        UART_DATA = *buf++;
    }
}
