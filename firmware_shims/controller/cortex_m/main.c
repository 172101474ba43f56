/* TARS reference controller firmware (docs/controller.md): the controller
 * library (../ctrl.c) on an STM32F4. Three pieces meet here:
 *   USART2 interrupt  received bytes into a ring; frames to send out of one
 *   SysTick (1 kHz)   the servo-loop hook and ctrl_tick (watchdog, STATE)
 *   TIM2              free-running 1 MHz: the controller's clock
 *   IWDG              the hardware watchdog, fed from the main loop only:
 *                     a firmware that hangs resets the board, and the
 *                     drives come up off (ENABLE is needed again)
 * The main loop drains the receive ring into ctrl_rx; nothing that decodes
 * or encodes runs in an interrupt, so the ISRs stay a few cycles long. */
#include <stdint.h>

#include "board.h"
#include "ctrl.h"
#include "servo_hook.h"

#define RING 512u /* power of two */

static volatile uint8_t rx_ring[RING], tx_ring[RING];
static volatile uint32_t rx_head, rx_tail, tx_head, tx_tail;
static volatile uint32_t rx_overruns, tx_drops;
static volatile uint32_t servo_due;

static ctrl_t ctl;
static ctrl_config_t cfg;

void USART2_IRQHandler(void)
{
    uint32_t sr = USART2_SR;
    if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
        uint8_t b = (uint8_t)USART2_DR; /* reading DR also clears ORE */
        if (sr & USART_SR_ORE)
            rx_overruns++;
        uint32_t next = (rx_head + 1) & (RING - 1);
        if (next != rx_tail) {
            rx_ring[rx_head] = b;
            rx_head = next;
        } else {
            rx_overruns++; /* the decoder resyncs at the next delimiter */
        }
    }
    /* As many bytes as the data register takes now: one or two on silicon
     * (TXE drops at each write), all of them on an emulated USART whose
     * writes complete at once (QEMU). */
    while ((USART2_CR1 & USART_CR1_TXEIE) && (USART2_SR & USART_SR_TXE)) {
        if (tx_tail != tx_head) {
            USART2_DR = tx_ring[tx_tail];
            tx_tail = (tx_tail + 1) & (RING - 1);
        } else {
            USART2_CR1 &= ~USART_CR1_TXEIE;
        }
    }
}

void SysTick_Handler(void)
{
    servo_due = 1;
}

/* ctrl's tx: whole frames into the ring or none (a half frame would cost
 * the host two frames instead of one). Called from the main loop only. */
static void uart_tx(void *user, const uint8_t *frame, uint32_t len)
{
    (void)user;
    uint32_t used = (tx_head - tx_tail) & (RING - 1);
    if (len > RING - 1 - used) {
        tx_drops++;
        return;
    }
    for (uint32_t i = 0; i < len; i++) {
        tx_ring[tx_head] = frame[i];
        tx_head = (tx_head + 1) & (RING - 1);
    }
    USART2_CR1 |= USART_CR1_TXEIE;
    /* Pend the USART interrupt too: TXE is already set, and an interrupt
     * controller (or an emulated USART: QEMU 7.2's raises no TXE interrupt)
     * that saw no edge would leave the frame in the ring. */
    NVIC_ISPR1 = 1u << (USART2_IRQN - 32u);
}

/* Time from TIM2, a free-running 32-bit counter at 1 MHz (wraps with the
 * wire's controller_us): never late, whatever delays an interrupt. A clock
 * counted in SysTick interrupts lost every tick that came late (seen in
 * QEMU on a loaded host: the controller's time ran at a third of real
 * time, so the arm moved at a third of its speed and the server aborted
 * the plan for a following error). */
static uint32_t now_us(void)
{
    return TIM2_CNT;
}

static void board_init(void)
{
    RCC_AHB1ENR |= 1u;                                        /* GPIOA */
    RCC_APB1ENR |= 1u << 17;                                  /* USART2 */
    GPIOA_MODER = (GPIOA_MODER & ~(0xFu << 4)) | (0xAu << 4); /* PA2, PA3: AF */
    GPIOA_AFRL = (GPIOA_AFRL & ~(0xFFu << 8)) | (0x77u << 8); /* AF7 = USART2 */
    USART2_BRR = (CORE_HZ + BAUD / 2) / BAUD;
    USART2_CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    NVIC_ISER1 = 1u << (USART2_IRQN - 32u);
    RCC_APB1ENR |= 1u;                        /* TIM2 */
    TIM2_PSC = TIMCLK_HZ / 1000000u - 1u;     /* 1 MHz */
    TIM2_ARR = 0xFFFFFFFFu;
    TIM2_EGR = 1u; /* update event: the prescaler takes effect */
    TIM2_CNT = 0;
    TIM2_CR1 = 1u; /* CEN */
    SYST_RVR = CORE_HZ / 1000u - 1u;
    SYST_CVR = 0;
    SYST_CSR = 7u; /* core clock, interrupt, enable */
    /* IWDG: 32 kHz / 32 = 1 kHz, reload 50 -> a 50 ms hardware watchdog. */
    IWDG_KR = 0x5555;
    IWDG_PR = 3;
    IWDG_RLR = 50;
    IWDG_KR = 0xCCCC;
}

int main(void)
{
    board_init();
    ctrl_config_puma560(&cfg);
    int32_t q[CTRL_JOINTS];
    int16_t qd[CTRL_JOINTS] = {0};
    servo_hook_init(q);
    ctrl_init(&ctl, &cfg, uart_tx, 0, q);
    uint32_t last = now_us();
    for (;;) {
        while (rx_tail != rx_head) {
            uint8_t chunk[64];
            uint32_t n = 0;
            while (rx_tail != rx_head && n < sizeof chunk) {
                chunk[n++] = rx_ring[rx_tail];
                rx_tail = (rx_tail + 1) & (RING - 1);
            }
            ctrl_rx(&ctl, chunk, n, now_us());
        }
        if (servo_due) {
            servo_due = 0;
            uint32_t t = now_us();
            ctrl_servo_cmd_t cmd;
            ctrl_tick(&ctl, t, &cmd);
            bool moving = servo_hook_step(&cfg, &cmd, t - last ? t - last : 1, q, qd);
            ctrl_set_measured(&ctl, q, qd, cmd.gripper, moving);
            last = t;
        }
        IWDG_KR = 0xAAAA; /* feed the hardware watchdog: the loop is alive */
        __asm__ volatile("wfi");
    }
}
