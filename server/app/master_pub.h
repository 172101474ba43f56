/* The master arm on the server: a thread that reads the DAQ board
 * (server/master) and publishes every sample on TARS_MASTER_ARM. */
#ifndef TARS_SERVER_MASTER_PUB_H
#define TARS_SERVER_MASTER_PUB_H

#include <lcm/lcm.h>
#include <stddef.h>

#define TARS_CHANNEL_MASTER_ARM "TARS_MASTER_ARM"

typedef struct master_pub master_pub_t;

/* Opens spec (usb:VID:PID[?serial=S] or serial:/dev/tty...) with the
 * calibration file calib_path ("" = built-in defaults) and starts the
 * thread. NULL + err naming the device or file on failure. */
master_pub_t *master_pub_start(lcm_t *lcm, const char *spec, const char *calib_path, char *err,
                               size_t errlen);

/* The last link state (master_arm_t.LINK_*); any thread. */
int master_pub_link(const master_pub_t *mp);

/* Stops the thread and closes the device; NULL ok. */
void master_pub_destroy(master_pub_t *mp);

#endif
