/* tars-server configuration parsing: strict, every error names its source. */
#include "config.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <linux/videodev2.h>

void server_config_defaults(server_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->width = 640;
    cfg->height = 480;
    cfg->fps = 30;
    cfg->buffers = 4;
    cfg->status_hz = 2.0;
    cfg->jpeg_quality = 85;
}

static int parse_int(const char *s, int lo, int hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end != '\0' || v < lo || v > hi)
        return -EINVAL;
    *out = (int)v;
    return 0;
}

static int set_spec(char *dst, const char *value, const char *scheme, const char *key,
                    char *err, size_t errlen)
{
    size_t n = strlen(scheme);
    if (value[0] != '\0' && strncmp(value, scheme, n) != 0) {
        snprintf(err, errlen, "%s: '%s' is not a %s device (expected %s/path)", key, value,
                 scheme, scheme);
        return -EINVAL;
    }
    if (strlen(value) >= SERVER_SPEC_MAX) {
        snprintf(err, errlen, "%s: longer than %d characters", key, SERVER_SPEC_MAX - 1);
        return -EINVAL;
    }
    strcpy(dst, value);
    return 0;
}

int server_config_set(server_config_t *cfg, const char *key, const char *value, char *err,
                      size_t errlen)
{
    int v;
    if (!strcmp(key, "left"))
        return set_spec(cfg->left, value, "v4l2:", key, err, errlen);
    if (!strcmp(key, "right"))
        return set_spec(cfg->right, value, "v4l2:", key, err, errlen);
    if (!strcmp(key, "robot"))
        return set_spec(cfg->robot, value, "serial:", key, err, errlen);
    if (!strcmp(key, "lcm"))
        return set_spec(cfg->lcm, value, "", key, err, errlen);
    if (!strcmp(key, "master")) {
        if (value[0] && strncmp(value, "usb:", 4) && strncmp(value, "serial:", 7)) {
            snprintf(err, errlen, "master: '%s' is not usb:VID:PID[?serial=S] or serial:/path",
                     value);
            return -EINVAL;
        }
        return set_spec(cfg->master, value, "", key, err, errlen);
    }
    if (!strcmp(key, "master_calib"))
        return set_spec(cfg->master_calib, value, "", key, err, errlen);
    if (!strcmp(key, "width") || !strcmp(key, "height")) {
        if (parse_int(value, 16, 8192, &v)) {
            snprintf(err, errlen, "%s: '%s' is not a size in pixels (16..8192)", key, value);
            return -EINVAL;
        }
        *(key[0] == 'w' ? &cfg->width : &cfg->height) = v;
        return 0;
    }
    if (!strcmp(key, "fps")) {
        if (parse_int(value, 1, 1000, &cfg->fps)) {
            snprintf(err, errlen, "fps: '%s' is not a frame rate (1..1000)", value);
            return -EINVAL;
        }
        return 0;
    }
    if (!strcmp(key, "buffers")) {
        if (parse_int(value, 2, 32, &cfg->buffers)) {
            snprintf(err, errlen, "buffers: '%s' is not a buffer count (2..32)", value);
            return -EINVAL;
        }
        return 0;
    }
    if (!strcmp(key, "pair_tolerance_us")) {
        if (parse_int(value, 0, 1000000, &cfg->pair_tolerance_us)) {
            snprintf(err, errlen, "pair_tolerance_us: '%s' is not 0..1000000", value);
            return -EINVAL;
        }
        return 0;
    }
    if (!strcmp(key, "format")) {
        static const struct { const char *name; uint32_t fourcc; } formats[] = {
            {"YUYV", V4L2_PIX_FMT_YUYV}, {"RGB24", V4L2_PIX_FMT_RGB24},
            {"GREY", V4L2_PIX_FMT_GREY}, {"MJPEG", V4L2_PIX_FMT_MJPEG}};
        for (size_t i = 0; i < sizeof formats / sizeof formats[0]; i++) {
            if (!strcasecmp(value, formats[i].name)) {
                cfg->fourcc = formats[i].fourcc;
                return 0;
            }
        }
        snprintf(err, errlen, "format: '%s' is not one of YUYV, RGB24, GREY, MJPEG", value);
        return -EINVAL;
    }
    if (!strcmp(key, "encoding")) {
        if (strcmp(value, "raw") && strcmp(value, "jpeg")) {
            snprintf(err, errlen, "encoding: '%s' is not raw or jpeg", value);
            return -EINVAL;
        }
        cfg->jpeg = value[0] == 'j';
        return 0;
    }
    if (!strcmp(key, "jpeg_quality")) {
        if (parse_int(value, 1, 100, &cfg->jpeg_quality)) {
            snprintf(err, errlen, "jpeg_quality: '%s' is not 1..100", value);
            return -EINVAL;
        }
        return 0;
    }
    if (!strcmp(key, "key")) {
        if (!value[0]) {
            snprintf(err, errlen, "key: empty path (want a key file from tars-keygen)");
            return -EINVAL;
        }
        if (cfg->num_keys >= SERVER_KEYS_MAX) {
            snprintf(err, errlen, "key: more than %d key files", SERVER_KEYS_MAX);
            return -EINVAL;
        }
        if (strlen(value) >= SERVER_SPEC_MAX) {
            snprintf(err, errlen, "key: longer than %d characters", SERVER_SPEC_MAX - 1);
            return -EINVAL;
        }
        strcpy(cfg->keys[cfg->num_keys++], value);
        return 0;
    }
    if (!strcmp(key, "following_error_rad")) {
        char *end;
        double rad = strtod(value, &end);
        if (end == value || *end || !isfinite(rad) || rad < 0.001 || rad > 0.5) {
            snprintf(err, errlen, "following_error_rad: '%s' is not 0.001..0.5 rad", value);
            return -EINVAL;
        }
        cfg->following_error_rad = rad;
        return 0;
    }
    if (!strcmp(key, "reduced_speed")) {
        if (strcmp(value, "0") && strcmp(value, "1")) {
            snprintf(err, errlen, "reduced_speed: '%s' is not 0 or 1", value);
            return -EINVAL;
        }
        cfg->reduced_speed = value[0] == '1';
        return 0;
    }
    if (!strcmp(key, "status_hz")) {
        char *end;
        double hz = strtod(value, &end);
        if (end == value || *end || !isfinite(hz) || hz < 0.1 || hz > 100) {
            snprintf(err, errlen, "status_hz: '%s' is not a rate in Hz (0.1..100)", value);
            return -EINVAL;
        }
        cfg->status_hz = hz;
        return 0;
    }
    snprintf(err, errlen, "unknown key '%s' (known: left, right, robot, lcm, width, height, "
                          "fps, format, buffers, pair_tolerance_us, encoding, jpeg_quality, status_hz, key, "
                          "following_error_rad, reduced_speed, master, master_calib)", key);
    return -EINVAL;
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
        *--e = '\0';
    return s;
}

int server_config_load(server_config_t *cfg, const char *path, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        int e = errno;
        snprintf(err, errlen, "config %s: %s", path, strerror(e));
        return -e;
    }
    char line[1024], why[512];
    int lineno = 0, rc = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        if (!strchr(line, '\n') && !feof(f)) {
            snprintf(err, errlen, "config %s:%d: line longer than %zu characters", path, lineno,
                     sizeof line - 2);
            rc = -EINVAL;
            break;
        }
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        char *s = trim(line);
        if (*s == '\0')
            continue;
        char *eq = strchr(s, '=');
        if (!eq) {
            snprintf(err, errlen, "config %s:%d: expected 'key = value', got '%s'", path, lineno,
                     s);
            rc = -EINVAL;
            break;
        }
        *eq = '\0';
        if (server_config_set(cfg, trim(s), trim(eq + 1), why, sizeof why)) {
            snprintf(err, errlen, "config %s:%d: %s", path, lineno, why);
            rc = -EINVAL;
            break;
        }
    }
    fclose(f);
    return rc;
}

int server_config_check(const server_config_t *cfg, char *err, size_t errlen)
{
    if ((cfg->left[0] == '\0') != (cfg->right[0] == '\0')) {
        snprintf(err, errlen, "cameras: give both --left and --right (a stereo pair), or neither");
        return -EINVAL;
    }
    if (cfg->left[0] && !strcmp(cfg->left, cfg->right)) {
        snprintf(err, errlen, "cameras: --left and --right name the same device %s", cfg->left);
        return -EINVAL;
    }
    if (cfg->num_keys && !cfg->robot[0]) {
        snprintf(err, errlen, "--key enables plan execution, which needs --robot");
        return -EINVAL;
    }
    if (!cfg->left[0] && !cfg->robot[0] && !cfg->master[0]) {
        snprintf(err, errlen,
                 "nothing to serve: give --left/--right cameras, --robot and/or --master");
        return -EINVAL;
    }
    return 0;
}
