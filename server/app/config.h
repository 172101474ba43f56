/* tars-server configuration: a `key = value` file and/or command-line flags
 * of the same names (flags win). See docs/server.md. */
#ifndef TARS_SERVER_CONFIG_H
#define TARS_SERVER_CONFIG_H

#include <stddef.h>
#include <stdint.h>

#define SERVER_SPEC_MAX 256
#define SERVER_KEYS_MAX 16 /* = AUTH_MAX_KEYS */

typedef struct server_config {
    char left[SERVER_SPEC_MAX]; /* v4l2:/dev/video0, "" = no cameras */
    char right[SERVER_SPEC_MAX];
    char robot[SERVER_SPEC_MAX];        /* serial:/dev/ttyUSB0?baud=115200, "" = none */
    char master[SERVER_SPEC_MAX];       /* usb:1209:0001 or serial:/dev/ttyACM0, "" = none */
    char master_calib[SERVER_SPEC_MAX]; /* master-arm calibration file, "" = defaults */
    char lcm[SERVER_SPEC_MAX];          /* LCM URL, "" = LCM's default */
    int width, height, fps, buffers;
    uint32_t fourcc; /* preferred pixel format, 0 = first of YUYV, RGB24, GREY */
    double status_hz;
    int jpeg;              /* 1: publish JPEG (TurboJPEG) instead of raw */
    int jpeg_quality;      /* 1..100 */
    int pair_tolerance_us; /* 0 = half a frame period */
    /* Plan execution (docs/safety.md "Execution"): enabled by one or more
     * shared key files; each `key` line / --key flag adds one. */
    char keys[SERVER_KEYS_MAX][SERVER_SPEC_MAX];
    int num_keys;
    double following_error_rad; /* 0 = the executor's default */
    int reduced_speed;          /* 1: plans must keep the flange <= 250 mm/s */
    int command_rcvbuf;         /* TARS_COMMAND socket's buffer, bytes; 0 = 16 MiB */
} server_config_t;

void server_config_defaults(server_config_t *cfg);

/* Reads FILE into cfg. 0 or -errno / -EINVAL; err names file:line and key. */
int server_config_load(server_config_t *cfg, const char *path, char *err, size_t errlen);

/* Sets one key from a string, as in the file. 0 or -EINVAL with err naming
 * the key and what it accepts. */
int server_config_set(server_config_t *cfg, const char *key, const char *value, char *err,
                      size_t errlen);

/* The keys, one table for the file, the flags and the messages: the flag of
 * a key is --FLAG; a key without an argument is a switch meaning "1". */
typedef struct server_config_key server_config_key_t;
size_t server_config_num_keys(void);
const server_config_key_t *server_config_key_at(size_t i);        /* NULL past the end */
const char *server_config_key_name(const server_config_key_t *k); /* "pair_tolerance_us" */
const char *server_config_key_flag(const server_config_key_t *k); /* "pair-tolerance-us" */
int server_config_key_has_arg(const server_config_key_t *k);

/* Whole-config checks that no single key can make (left without right...). */
int server_config_check(const server_config_t *cfg, char *err, size_t errlen);

#endif
