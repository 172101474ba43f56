/* The reference board: an STM32F4 (Cortex-M4, e.g. a Nucleo-F411RE) at
 * 16 MHz HSI, USART2 on PA2/PA3 (the ST-LINK's virtual COM port) at
 * 115200 8N1, SysTick at 1 kHz for the servo loop, IWDG as the hardware
 * watchdog. Only these registers are touched; a lab porting to another MCU
 * replaces this file and the two functions of servo_hook.c. */
#ifndef TARS_FW_BOARD_H
#define TARS_FW_BOARD_H

#include <stdint.h>

#define REG(addr) (*(volatile uint32_t *)(addr))

#ifndef CORE_HZ
#define CORE_HZ 16000000u /* HSI; the QEMU build (netduinoplus2) passes its 168 MHz */
#endif
#ifndef TIMCLK_HZ
#define TIMCLK_HZ CORE_HZ /* APB1 timer clock (APB1 prescaler 1); QEMU's model: 1 GHz */
#endif
#define BAUD 115200u

/* RCC */
#define RCC_AHB1ENR REG(0x40023830)
#define RCC_APB1ENR REG(0x40023840)
/* TIM2: 32-bit general-purpose timer on APB1 */
#define TIM2_CR1 REG(0x40000000)
#define TIM2_EGR REG(0x40000014)
#define TIM2_CNT REG(0x40000024)
#define TIM2_PSC REG(0x40000028)
#define TIM2_ARR REG(0x4000002C)
/* GPIOA */
#define GPIOA_MODER REG(0x40020000)
#define GPIOA_AFRL REG(0x40020020)
/* USART2 */
#define USART2_SR REG(0x40004400)
#define USART2_DR REG(0x40004404)
#define USART2_BRR REG(0x40004408)
#define USART2_CR1 REG(0x4000440C)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_SR_ORE (1u << 3)
#define USART_CR1_UE (1u << 13)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RE (1u << 2)
/* NVIC, SysTick */
#define NVIC_ISER1 REG(0xE000E104)
#define NVIC_ISPR1 REG(0xE000E204)
#define USART2_IRQN 38u
#define SYST_CSR REG(0xE000E010)
#define SYST_RVR REG(0xE000E014)
#define SYST_CVR REG(0xE000E018)
/* IWDG: LSI ~32 kHz */
#define IWDG_KR REG(0x40003000)
#define IWDG_PR REG(0x40003004)
#define IWDG_RLR REG(0x40003008)

#endif
