/* tars-server configuration parsing: strict, every error names its source. */
#include "config.h"

#include "tars_file.h"
#include "tars_parse.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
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

/* ---- the one table of keys ---------------------------------------------
 * Each key is a config-file key and a flag of the same name ('_' -> '-');
 * main.c builds its getopt table from this one, and the "known keys" list
 * of the unknown-key message is printed from it too, so nothing else has to
 * be kept in step. */

typedef int (*config_setter_t)(server_config_t *cfg, const server_config_key_t *k,
                               const char *value, char *err, size_t errlen);

struct server_config_key {
    const char *key;  /* config key */
    const char *flag; /* long option, without "--" */
    int has_arg;      /* 0: a switch (the flag means value "1") */
    config_setter_t set;
    size_t offset;    /* of the field in server_config_t */
    double lo, hi;    /* numeric range */
    const char *what; /* what the key accepts, for error messages */
};

#define FIELD(f) offsetof(server_config_t, f)

static void *field(server_config_t *cfg, const server_config_key_t *k)
{
    return (char *)cfg + k->offset;
}

static int bad(const server_config_key_t *k, const char *value, char *err, size_t errlen)
{
    snprintf(err, errlen, "%s: '%s' is not %s", k->key, value, k->what);
    return -EINVAL;
}

static int copy_spec(char *dst, const char *key, const char *value, char *err, size_t errlen)
{
    if (strlen(value) >= SERVER_SPEC_MAX) {
        snprintf(err, errlen, "%s: longer than %d characters", key, SERVER_SPEC_MAX - 1);
        return -EINVAL;
    }
    strcpy(dst, value);
    return 0;
}

/* A device spec: "" or starting with the scheme in k->what ("v4l2:"...). */
static int set_device(server_config_t *cfg, const server_config_key_t *k, const char *value,
                      char *err, size_t errlen)
{
    size_t n = strlen(k->what);
    if (value[0] != '\0' && strncmp(value, k->what, n) != 0) {
        snprintf(err, errlen, "%s: '%s' is not a %s device (expected %s/path)", k->key, value,
                 k->what, k->what);
        return -EINVAL;
    }
    return copy_spec(field(cfg, k), k->key, value, err, errlen);
}

static int set_text(server_config_t *cfg, const server_config_key_t *k, const char *value,
                    char *err, size_t errlen)
{
    return copy_spec(field(cfg, k), k->key, value, err, errlen);
}

static int set_master(server_config_t *cfg, const server_config_key_t *k, const char *value,
                      char *err, size_t errlen)
{
    if (value[0] && strncmp(value, "usb:", 4) && strncmp(value, "serial:", 7))
        return bad(k, value, err, errlen);
    return copy_spec(field(cfg, k), k->key, value, err, errlen);
}

static int set_int(server_config_t *cfg, const server_config_key_t *k, const char *value, char *err,
                   size_t errlen)
{
    if (tars_parse_int(value, (long)k->lo, (long)k->hi, (int *)field(cfg, k)))
        return bad(k, value, err, errlen);
    return 0;
}

static int set_double(server_config_t *cfg, const server_config_key_t *k, const char *value,
                      char *err, size_t errlen)
{
    if (tars_parse_double(value, k->lo, k->hi, (double *)field(cfg, k)))
        return bad(k, value, err, errlen);
    return 0;
}

static int set_bool(server_config_t *cfg, const server_config_key_t *k, const char *value,
                    char *err, size_t errlen)
{
    if (strcmp(value, "0") && strcmp(value, "1"))
        return bad(k, value, err, errlen);
    *(int *)field(cfg, k) = value[0] == '1';
    return 0;
}

static int set_format(server_config_t *cfg, const server_config_key_t *k, const char *value,
                      char *err, size_t errlen)
{
    static const struct {
        const char *name;
        uint32_t fourcc;
    } formats[] = {{"YUYV", V4L2_PIX_FMT_YUYV},
                   {"RGB24", V4L2_PIX_FMT_RGB24},
                   {"GREY", V4L2_PIX_FMT_GREY},
                   {"MJPEG", V4L2_PIX_FMT_MJPEG}};
    for (size_t i = 0; i < sizeof formats / sizeof formats[0]; i++) {
        if (!strcasecmp(value, formats[i].name)) {
            cfg->fourcc = formats[i].fourcc;
            return 0;
        }
    }
    return bad(k, value, err, errlen);
}

static int set_encoding(server_config_t *cfg, const server_config_key_t *k, const char *value,
                        char *err, size_t errlen)
{
    if (strcmp(value, "raw") && strcmp(value, "jpeg"))
        return bad(k, value, err, errlen);
    cfg->jpeg = value[0] == 'j';
    return 0;
}

/* key: one more key file (repeatable). */
static int add_key(server_config_t *cfg, const server_config_key_t *k, const char *value, char *err,
                   size_t errlen)
{
    if (!value[0]) {
        snprintf(err, errlen, "key: empty path (want a key file from tars-keygen)");
        return -EINVAL;
    }
    if (cfg->num_keys >= SERVER_KEYS_MAX) {
        snprintf(err, errlen, "key: more than %d key files", SERVER_KEYS_MAX);
        return -EINVAL;
    }
    int rc = copy_spec(cfg->keys[cfg->num_keys], k->key, value, err, errlen);
    if (rc == 0)
        cfg->num_keys++;
    return rc;
}

static const server_config_key_t keys[] = {
    {"left", "left", 1, set_device, FIELD(left), 0, 0, "v4l2:"},
    {"right", "right", 1, set_device, FIELD(right), 0, 0, "v4l2:"},
    {"robot", "robot", 1, set_device, FIELD(robot), 0, 0, "serial:"},
    {"lcm", "lcm", 1, set_text, FIELD(lcm), 0, 0, "an LCM URL"},
    {"width", "width", 1, set_int, FIELD(width), 16, 8192, "a size in pixels (16..8192)"},
    {"height", "height", 1, set_int, FIELD(height), 16, 8192, "a size in pixels (16..8192)"},
    {"fps", "fps", 1, set_int, FIELD(fps), 1, 1000, "a frame rate (1..1000)"},
    {"format", "format", 1, set_format, 0, 0, 0, "one of YUYV, RGB24, GREY, MJPEG"},
    {"buffers", "buffers", 1, set_int, FIELD(buffers), 2, 32, "a buffer count (2..32)"},
    {"pair_tolerance_us", "pair-tolerance-us", 1, set_int, FIELD(pair_tolerance_us), 0, 1000000,
     "0..1000000"},
    {"encoding", "encoding", 1, set_encoding, 0, 0, 0, "raw or jpeg"},
    {"jpeg_quality", "jpeg-quality", 1, set_int, FIELD(jpeg_quality), 1, 100, "1..100"},
    {"status_hz", "status-hz", 1, set_double, FIELD(status_hz), 0.1, 100,
     "a rate in Hz (0.1..100)"},
    {"key", "key", 1, add_key, 0, 0, 0, "a key file"},
    {"following_error_rad", "following-error-rad", 1, set_double, FIELD(following_error_rad), 0.001,
     0.5, "0.001..0.5 rad"},
    {"reduced_speed", "reduced-speed", 0, set_bool, FIELD(reduced_speed), 0, 0, "0 or 1"},
    {"command_rcvbuf", "command-rcvbuf", 1, set_int, FIELD(command_rcvbuf), 0, 1 << 30,
     "a size in bytes (0..1073741824; 0 = 16 MiB)"},
    {"master", "master", 1, set_master, FIELD(master), 0, 0,
     "usb:VID:PID[?serial=S] or serial:/path"},
    {"master_calib", "master-calib", 1, set_text, FIELD(master_calib), 0, 0, "a file"},
};
#define NUM_KEYS (sizeof keys / sizeof keys[0])

size_t server_config_num_keys(void)
{
    return NUM_KEYS;
}

const server_config_key_t *server_config_key_at(size_t i)
{
    return i < NUM_KEYS ? &keys[i] : NULL;
}

const char *server_config_key_name(const server_config_key_t *k)
{
    return k->key;
}

const char *server_config_key_flag(const server_config_key_t *k)
{
    return k->flag;
}

int server_config_key_has_arg(const server_config_key_t *k)
{
    return k->has_arg;
}

int server_config_set(server_config_t *cfg, const char *key, const char *value, char *err,
                      size_t errlen)
{
    for (size_t i = 0; i < NUM_KEYS; i++)
        if (!strcmp(key, keys[i].key))
            return keys[i].set(cfg, &keys[i], value, err, errlen);
    int n = snprintf(err, errlen, "unknown key '%s' (known:", key);
    for (size_t i = 0; i < NUM_KEYS && n >= 0 && (size_t)n < errlen; i++)
        n += snprintf(err + n, errlen - (size_t)n, "%s %s", i ? "," : "", keys[i].key);
    if (n >= 0 && (size_t)n < errlen)
        snprintf(err + n, errlen - (size_t)n, ")");
    return -EINVAL;
}

int server_config_load(server_config_t *cfg, const char *path, char *err, size_t errlen)
{
    const char *open_why = "";
    FILE *f = tars_fopen_regular(path, &open_why);
    if (!f) {
        int e = errno;
        snprintf(err, errlen, "config %s: %s", path, open_why);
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
        char *s = tars_trim(line);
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
        if (server_config_set(cfg, tars_trim(s), tars_trim(eq + 1), why, sizeof why)) {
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
