/* The board's servo loop (servo_hook.c): measured pose in, commands out. */
#ifndef TARS_FW_SERVO_HOOK_H
#define TARS_FW_SERVO_HOOK_H

#include <stdbool.h>
#include <stdint.h>

#include "ctrl.h"

/* The encoders' pose at power-up. */
void servo_hook_init(int32_t q_urad[CTRL_JOINTS]);
/* One servo period: command the amplifiers from cmd (hold = brake where
 * you are, !drives_on = amplifiers off), read the encoders back. Returns
 * whether any joint is still moving toward its target. */
bool servo_hook_step(const ctrl_config_t *cfg, const ctrl_servo_cmd_t *cmd, uint32_t dt_us,
                     int32_t q_urad[CTRL_JOINTS], int16_t qd_mrad_s[CTRL_JOINTS]);

#endif
