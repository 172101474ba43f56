/* The servo-loop hook: where a lab's board meets its amplifiers. This
 * reference version has no amplifiers: it integrates the commanded motion
 * (an ideal servo, as tars-ctrl-host does), so the firmware runs and
 * reports on a bare development board. Replace the two functions with the
 * encoder read-out and the amplifier commands (docs/controller.md). */
#include "servo_hook.h"

/* The ideal servo's pose at power-up: the emulators' start pose (0, 45°,
 * -180°, 0, 45°, 0), as tars-ctrl-host, in µrad. A real board reads its
 * encoders here instead. */
static int32_t pos[CTRL_JOINTS] = {0, 785398, -3141593, 0, 785398, 0};

void servo_hook_init(int32_t q_urad[CTRL_JOINTS])
{
    for (int j = 0; j < CTRL_JOINTS; j++)
        q_urad[j] = pos[j];
}

bool servo_hook_step(const ctrl_config_t *cfg, const ctrl_servo_cmd_t *cmd, uint32_t dt_us,
                     int32_t q_urad[CTRL_JOINTS], int16_t qd_mrad_s[CTRL_JOINTS])
{
    bool moving = false;
    for (int j = 0; j < CTRL_JOINTS; j++) {
        int32_t goal = cmd->drives_on && !cmd->hold ? cmd->target_urad[j] : pos[j];
        int32_t step = (int32_t)((int64_t)cfg->vmax_urad_s[j] * dt_us / 1000000);
        int32_t d = goal - pos[j];
        d = d > step ? step : d < -step ? -step : d;
        pos[j] += d;
        q_urad[j] = pos[j];
        qd_mrad_s[j] = (int16_t)((int64_t)d * 1000 / (int64_t)dt_us);
        moving = moving || pos[j] != goal;
    }
    return moving;
}
