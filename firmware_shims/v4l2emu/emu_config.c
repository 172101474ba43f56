/* Parser for TARS_V4L2EMU / TARS_V4L2EMU_CONFIG device specs.
 * No allocation and no I/O: the preload library runs this from the first
 * open() of the process, possibly very early, and the tests link it directly. */
#include "emu_config.h"

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include <linux/videodev2.h>

#define DEFAULT_FORMATS "YUYV,RGB24,GREY"

static const struct emu_size std_sizes[] = {{320, 240}, {640, 480}, {800, 600}, {1280, 720}};
static const uint32_t std_fps[] = {5, 10, 15, 30, 60};

/* ---- small helpers ---------------------------------------------------- */

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

static uint32_t gcd32(uint32_t a, uint32_t b)
{
    while (b) {
        uint32_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

/* Decodes %XX escapes (so a name can hold '&', ';' or spaces). Returns the
 * decoded length or -1 on a bad escape or overflow. */
static int percent_decode(const char *s, size_t len, char *out, size_t cap)
{
    size_t o = 0;
    for (size_t i = 0; i < len; i++) {
        char c = s[i];
        if (c == '%') {
            unsigned v = 0;
            if (i + 2 >= len)
                return -1;
            for (int k = 1; k <= 2; k++) {
                char h = s[i + k];
                v <<= 4;
                if (h >= '0' && h <= '9')
                    v |= (unsigned)(h - '0');
                else if (h >= 'a' && h <= 'f')
                    v |= (unsigned)(h - 'a' + 10);
                else if (h >= 'A' && h <= 'F')
                    v |= (unsigned)(h - 'A' + 10);
                else
                    return -1;
            }
            c = (char)v;
            i += 2;
        }
        if (o + 1 >= cap)
            return -1;
        out[o++] = c;
    }
    out[o] = '\0';
    return (int)o;
}

/* Parses a decimal integer in [lo, hi] from the whole string. */
static int parse_int(const char *v, int64_t lo, int64_t hi, int64_t *out)
{
    const char *p = v;
    int neg = 0;
    int64_t x = 0;
    if (*p == '-' || *p == '+')
        neg = (*p++ == '-');
    if (*p < '0' || *p > '9')
        return -1;
    for (; *p; p++) {
        if (*p < '0' || *p > '9')
            return -1;
        x = x * 10 + (*p - '0');
        if (x > 1000000000000LL)
            return -1;
    }
    if (neg)
        x = -x;
    if (x < lo || x > hi)
        return -1;
    *out = x;
    return 0;
}

/* fps as a decimal with up to 3 fractional digits -> interval num/den. */
static int parse_fps(const char *v, struct emu_interval *out)
{
    uint64_t milli = 0;
    int frac = -1;
    const char *p = v;
    if (!*p)
        return -1;
    for (; *p; p++) {
        if (*p == '.') {
            if (frac >= 0)
                return -1;
            frac = 0;
            continue;
        }
        if (*p < '0' || *p > '9')
            return -1;
        if (frac >= 0 && ++frac > 3)
            return -1;
        milli = milli * 10 + (uint64_t)(*p - '0');
        if (milli > 100000000)
            return -1;
    }
    for (int f = frac < 0 ? 0 : frac; f < 3; f++)
        milli *= 10;
    if (milli == 0 || milli > 1000 * 1000)
        return -1;
    uint32_t num = 1000, den = (uint32_t)milli, g = gcd32(num, den);
    out->num = num / g;
    out->den = den / g;
    return 0;
}

/* ---- format names ------------------------------------------------------ */

static const struct {
    const char *name;
    uint32_t fourcc;
} format_names[] = {
    {"YUYV", V4L2_PIX_FMT_YUYV}, {"RGB24", V4L2_PIX_FMT_RGB24}, {"RGB3", V4L2_PIX_FMT_RGB24},
    {"GREY", V4L2_PIX_FMT_GREY}, {"MJPG", V4L2_PIX_FMT_MJPEG},  {"MJPEG", V4L2_PIX_FMT_MJPEG},
};

uint32_t emu_config_format_from_name(const char *name, size_t len)
{
    for (size_t i = 0; i < sizeof format_names / sizeof format_names[0]; i++) {
        const char *n = format_names[i].name;
        if (strlen(n) != len)
            continue;
        size_t k = 0;
        for (; k < len; k++) {
            char c = name[k];
            if (c >= 'a' && c <= 'z')
                c = (char)(c - 'a' + 'A');
            if (c != n[k])
                break;
        }
        if (k == len)
            return format_names[i].fourcc;
    }
    return 0;
}

/* ---- keys ---------------------------------------------------------------- */

typedef int (*key_fn)(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen);

static int key_width(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t x;
    if (parse_int(v, 128, 4096, &x) || (x & 1)) {
        snprintf(err, errlen, "expected an even width in 128..4096, got \"%s\"", v);
        return -1;
    }
    d->width = (uint32_t)x;
    return 0;
}

static int key_height(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t x;
    if (parse_int(v, 32, 4096, &x)) {
        snprintf(err, errlen, "expected a height in 32..4096, got \"%s\"", v);
        return -1;
    }
    d->height = (uint32_t)x;
    return 0;
}

static int key_fps(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    if (parse_fps(v, &d->interval)) {
        snprintf(err, errlen,
                 "expected frames per second in (0, 1000], at most 3 decimals, got \"%s\"", v);
        return -1;
    }
    return 0;
}

static int key_formats(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    const char *p = v;
    d->nformats = 0;
    for (;;) {
        const char *e = strchr(p, ',');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        uint32_t f = emu_config_format_from_name(p, n);
        if (!f) {
            snprintf(err, errlen, "unknown format \"%.*s\" (known: YUYV, RGB24, GREY, MJPG)",
                     (int)n, p);
            return -1;
        }
        for (int i = 0; i < d->nformats; i++) {
            if (d->formats[i] == f) {
                snprintf(err, errlen, "format \"%.*s\" listed twice", (int)n, p);
                return -1;
            }
        }
        if (d->nformats == EMU_MAX_FORMATS) {
            snprintf(err, errlen, "more than %d formats", EMU_MAX_FORMATS);
            return -1;
        }
        d->formats[d->nformats++] = f;
        if (!e)
            break;
        p = e + 1;
    }
    return 0;
}

static int key_name(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    size_t n = strlen(v);
    if (n == 0 || n >= EMU_NAME_MAX) {
        snprintf(err, errlen, "expected 1..%d characters, got %zu", EMU_NAME_MAX - 1, n);
        return -1;
    }
    memcpy(d->name, v, n + 1);
    return 0;
}

static int key_phase_us(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t x;
    if (parse_int(v, -10000000, 10000000, &x)) {
        snprintf(err, errlen, "expected microseconds in -10000000..10000000, got \"%s\"", v);
        return -1;
    }
    d->phase_us = x;
    return 0;
}

static int key_hue(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t x;
    if (parse_int(v, 0, 359, &x)) {
        snprintf(err, errlen, "expected degrees in 0..359, got \"%s\"", v);
        return -1;
    }
    d->hue = (int)x;
    return 0;
}

static int key_source(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    /* The parser does no I/O, so an image file is only checked for being
     * named here; it is read when the stream starts (frame_source.h). */
    if (strcmp(v, "pattern") == 0) {
        snprintf(d->source, sizeof d->source, "%s", v);
        return 0;
    }
    if (strcmp(v, "scene") == 0) {
        snprintf(d->source, sizeof d->source, "%s", v);
        return 0;
    }
    if (strncmp(v, "image:", 6) == 0) {
        if (v[6] != '/') {
            snprintf(err, errlen, "expected image:/absolute/path.{ppm,jpg}, got \"%s\"", v);
            return -1;
        }
        if (strlen(v) >= sizeof d->source) {
            snprintf(err, errlen, "image path longer than %d characters", EMU_SOURCE_MAX - 7);
            return -1;
        }
        snprintf(d->source, sizeof d->source, "%s", v);
        return 0;
    }
    snprintf(err, errlen, "unknown frame source \"%s\" (known: pattern, image:PATH, scene)", v);
    return -1;
}

/* calib=, pose=, scene=: absolute file paths, read at STREAMON by the scene
 * source; truth=: a POSIX shared memory name ("/name"). */
static int path_key(const char *v, char *out, const char *what, char *err, size_t errlen)
{
    if (v[0] != '/' || strlen(v) >= EMU_SOURCE_MAX) {
        snprintf(err, errlen, "expected %s (absolute, under %d characters), got \"%s\"", what,
                 EMU_SOURCE_MAX, v);
        return -1;
    }
    snprintf(out, EMU_SOURCE_MAX, "%s", v);
    return 0;
}

static int key_calib(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return path_key(v, d->calib, "a camera_info YAML path", err, errlen);
}

static int key_pose(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return path_key(v, d->pose, "a camera pose YAML path", err, errlen);
}

static int key_scene(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return path_key(v, d->scene, "a scene objects YAML path", err, errlen);
}

static int key_truth(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    if (v[0] != '/' || !v[1] || strchr(v + 1, '/') || strlen(v) >= EMU_SOURCE_MAX) {
        snprintf(err, errlen, "expected a truth ring name like /tars-truth, got \"%s\"", v);
        return -1;
    }
    snprintf(d->truth, sizeof d->truth, "%s", v);
    return 0;
}

/* noise=S: a decimal with up to 2 fractional digits, parsed by hand because
 * strtod follows the host process's locale (a decimal comma). */
static int key_noise(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t hundredths = 0;
    int frac = -1, digits = 0;
    const char *p = v;
    for (; *p; p++) {
        if (*p == '.' && frac < 0) {
            frac = 0;
            continue;
        }
        if (*p < '0' || *p > '9' || (frac >= 0 && ++frac > 2) || hundredths > 100000)
            break;
        hundredths = hundredths * 10 + (*p - '0');
        digits++;
    }
    for (int f = frac < 0 ? 0 : frac; f < 2; f++)
        hundredths *= 10;
    if (*p || digits == 0 || hundredths > 5000) {
        snprintf(err, errlen, "expected a noise std dev in grey levels, 0..50, got \"%s\"", v);
        return -1;
    }
    d->noise = (double)hundredths / 100.0;
    return 0;
}

/* marker=0|1: the registration marker plate on the gripper (lab_scene.h). */
static int key_marker(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    if (strcmp(v, "0") && strcmp(v, "1")) {
        snprintf(err, errlen, "expected 0 or 1, got \"%s\"", v);
        return -1;
    }
    d->marker = v[0] == '1';
    return 0;
}

static int key_caps(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    static const char *const names[] = {"capture", "output", "m2m", "meta"};
    for (int i = 0; i < 4; i++) {
        if (strcmp(v, names[i]) == 0) {
            d->kind = (enum emu_kind)i;
            return 0;
        }
    }
    snprintf(err, errlen, "expected capture, output, m2m or meta, got \"%s\"", v);
    return -1;
}

/* A probability in [0, 1] with up to 6 decimals, as parts per million. */
static int key_drop(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    uint64_t ppm = 0;
    int frac = -1;
    const char *p = v;
    for (; *p; p++) {
        if (*p == '.' && frac < 0) {
            frac = 0;
            continue;
        }
        if (*p < '0' || *p > '9' || (frac >= 0 && ++frac > 6) || ppm > 10000000)
            break;
        ppm = ppm * 10 + (uint64_t)(*p - '0');
    }
    for (int f = frac < 0 ? 0 : frac; f < 6; f++)
        ppm *= 10;
    if (*p || p == v || ppm > 1000000) {
        snprintf(err, errlen, "expected a probability in 0..1, at most 6 decimals, got \"%s\"", v);
        return -1;
    }
    d->drop_ppm = (uint32_t)ppm;
    return 0;
}

/* Integer keys with their range and meaning, one helper for all of them. */
static int int_key(const char *v, int64_t lo, int64_t hi, const char *what, int64_t *out, char *err,
                   size_t errlen)
{
    if (parse_int(v, lo, hi, out)) {
        snprintf(err, errlen, "expected %s in %" PRId64 "..%" PRId64 ", got \"%s\"", what, lo, hi, v);
        return -1;
    }
    return 0;
}

static int key_drop_every(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t x;
    if (int_key(v, 2, 1000000, "frames", &x, err, errlen))
        return -1;
    d->drop_every = (uint32_t)x;
    return 0;
}

static int key_late_us(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return int_key(v, 0, 10000000, "microseconds", &d->late_us, err, errlen);
}

static int key_jitter_us(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return int_key(v, 0, 1000000, "microseconds", &d->jitter_us, err, errlen);
}

static int key_seed(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t x;
    if (int_key(v, 0, 1000000000000LL, "a seed", &x, err, errlen))
        return -1;
    d->seed = (uint64_t)x;
    return 0;
}

static int key_error_every(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    int64_t x;
    if (int_key(v, 1, 1000000, "buffers", &x, err, errlen))
        return -1;
    d->error_every = (uint32_t)x;
    return 0;
}

static int key_unplug_after(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return int_key(v, 0, 1000000000, "frames", &d->unplug_after, err, errlen);
}

static int key_replug_after_ms(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return int_key(v, 0, 3600000, "milliseconds", &d->replug_after_ms, err, errlen);
}

static int key_slow_dqbuf_us(struct emu_dev_cfg *d, const char *v, char *err, size_t errlen)
{
    return int_key(v, 0, 10000000, "microseconds", &d->slow_dqbuf_us, err, errlen);
}

static const struct {
    const char *key;
    key_fn fn;
} keys[] = {
    {"width", key_width}, {"height", key_height},     {"fps", key_fps}, {"formats", key_formats},
    {"name", key_name},   {"phase_us", key_phase_us}, {"hue", key_hue}, {"source", key_source},
    {"caps", key_caps},
    /* source=scene */
    {"calib", key_calib}, {"pose", key_pose}, {"truth", key_truth}, {"scene", key_scene},
    {"noise", key_noise}, {"marker", key_marker},
    /* fault injection */
    {"drop", key_drop}, {"drop_every", key_drop_every}, {"late_us", key_late_us},
    {"jitter_us", key_jitter_us}, {"seed", key_seed}, {"error_every", key_error_every},
    {"unplug_after", key_unplug_after}, {"replug_after_ms", key_replug_after_ms},
    {"slow_dqbuf_us", key_slow_dqbuf_us},
};
#define NKEYS (sizeof keys / sizeof keys[0])
_Static_assert(NKEYS <= 32, "the parser keeps one bit per key in an unsigned");

static size_t key_index(const char *key)
{
    size_t k = 0;
    while (k < NKEYS && strcmp(keys[k].key, key) != 0)
        k++;
    return k;
}

/* ---- derived lists ------------------------------------------------------ */

static void add_size(struct emu_dev_cfg *d, uint32_t w, uint32_t h)
{
    for (int i = 0; i < d->nsizes; i++)
        if (d->sizes[i].width == w && d->sizes[i].height == h)
            return;
    /* insertion sort by area, then width */
    int i = d->nsizes++;
    uint64_t a = (uint64_t)w * h;
    while (i > 0) {
        const struct emu_size *p = &d->sizes[i - 1];
        uint64_t pa = (uint64_t)p->width * p->height;
        if (pa < a || (pa == a && p->width < w))
            break;
        d->sizes[i] = d->sizes[i - 1];
        i--;
    }
    d->sizes[i].width = w;
    d->sizes[i].height = h;
}

/* a < b as durations */
static int interval_lt(struct emu_interval a, struct emu_interval b)
{
    return (uint64_t)a.num * b.den < (uint64_t)b.num * a.den;
}

static void add_rate(struct emu_dev_cfg *d, struct emu_interval iv)
{
    for (int i = 0; i < d->nrates; i++)
        if ((uint64_t)d->rates[i].num * iv.den == (uint64_t)iv.num * d->rates[i].den)
            return;
    int i = d->nrates++;
    while (i > 0 && interval_lt(iv, d->rates[i - 1])) {
        d->rates[i] = d->rates[i - 1];
        i--;
    }
    d->rates[i] = iv;
}

static void finish(struct emu_dev_cfg *d)
{
    d->nsizes = 0;
    for (size_t i = 0; i < sizeof std_sizes / sizeof std_sizes[0]; i++)
        add_size(d, std_sizes[i].width, std_sizes[i].height);
    add_size(d, d->width, d->height);
    d->nrates = 0;
    for (size_t i = 0; i < sizeof std_fps / sizeof std_fps[0]; i++)
        add_rate(d, (struct emu_interval){1, std_fps[i]});
    add_rate(d, d->interval);
}

/* ---- one spec ------------------------------------------------------------ */

int emu_config_parse_spec(const char *spec, size_t len, int index, struct emu_dev_cfg *out,
                          char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    out->index = index;
    out->width = 640;
    out->height = 480;
    out->interval = (struct emu_interval){1, 30};
    out->hue = (index * 120) % 360;
    snprintf(out->name, sizeof out->name, "TARS emulated camera %d", index);
    snprintf(out->source, sizeof out->source, "pattern");
    out->unplug_after = -1;
    out->replug_after_ms = -1;
    out->noise = 3.0;
    key_formats(out, DEFAULT_FORMATS, err, errlen);
    err[0] = '\0';

    const char *q = memchr(spec, '?', len);
    size_t plen = q ? (size_t)(q - spec) : len;
    if (plen == 0 || spec[0] != '/') {
        snprintf(err, errlen, "path: expected an absolute device path before '?'");
        return -EINVAL;
    }
    if (plen >= EMU_PATH_MAX) {
        snprintf(err, errlen, "path: longer than %d characters", EMU_PATH_MAX - 1);
        return -EINVAL;
    }
    memcpy(out->path, spec, plen);
    out->path[plen] = '\0';

    unsigned seen = 0; /* bit per key: a key given twice is an error */
    const char *p = q ? q + 1 : spec + len;
    const char *end = spec + len;
    while (p < end) {
        const char *amp = memchr(p, '&', (size_t)(end - p));
        const char *ie = amp ? amp : end;
        const char *eq = memchr(p, '=', (size_t)(ie - p));
        if (ie == p) { /* empty item, e.g. "a=1&&b=2" */
            p = ie + 1;
            continue;
        }
        if (!eq) {
            snprintf(err, errlen, "key \"%.*s\": expected key=value", (int)(ie - p), p);
            return -EINVAL;
        }
        size_t klen = (size_t)(eq - p);
        size_t k = 0;
        for (; k < NKEYS; k++)
            if (strlen(keys[k].key) == klen && memcmp(keys[k].key, p, klen) == 0)
                break;
        if (k == NKEYS) {
            snprintf(err, errlen, "key \"%.*s\": unknown key", (int)klen, p);
            return -EINVAL;
        }
        if (seen & (1u << k)) {
            snprintf(err, errlen, "key \"%s\": given twice", keys[k].key);
            return -EINVAL;
        }
        seen |= 1u << k;
        char val[256], why[200];
        if (percent_decode(eq + 1, (size_t)(ie - eq - 1), val, sizeof val) < 0) {
            snprintf(err, errlen, "key \"%s\": bad %%-escape or value too long", keys[k].key);
            return -EINVAL;
        }
        why[0] = '\0';
        if (keys[k].fn(out, val, why, sizeof why)) {
            snprintf(err, errlen, "key \"%s\": %s", keys[k].key, why);
            return -EINVAL;
        }
        p = ie + 1;
    }
    if ((seen & (1u << key_index("replug_after_ms"))) && out->unplug_after < 0) {
        snprintf(err, errlen, "key \"replug_after_ms\": needs unplug_after");
        return -EINVAL;
    }
    /* The scene source's files are all or nothing: a camera that cannot
     * film is a configuration error now, not a silent black stream later. */
    unsigned scene_keys = 0;
    static const char *const scene_names[] = {"calib", "pose", "truth", "scene", "noise", "marker"};
    for (int i = 0; i < 6; i++)
        scene_keys |= 1u << key_index(scene_names[i]);
    if (strcmp(out->source, "scene") == 0) {
        for (int i = 0; i < 3; i++)
            if (!(seen & (1u << key_index(scene_names[i])))) {
                snprintf(err, errlen, "key \"%s\": needed by source=scene", scene_names[i]);
                return -EINVAL;
            }
    } else if (seen & scene_keys) {
        for (int i = 0; i < 6; i++)
            if (seen & (1u << key_index(scene_names[i]))) {
                snprintf(err, errlen, "key \"%s\": only with source=scene", scene_names[i]);
                return -EINVAL;
            }
    }
    finish(out);
    out->ok = 1;
    return 0;
}

/* ---- whole configuration ---------------------------------------------- */

static uint64_t fnv1a(uint64_t h, const char *s)
{
    for (; s && *s; s++) {
        h ^= (unsigned char)*s;
        h *= 1099511628211ULL;
    }
    return h;
}

struct loader {
    struct emu_config *cfg;
    emu_config_report_fn report;
    void *ctx;
};

static void add_spec(struct loader *L, const char *where, const char *s, size_t n)
{
    while (n && is_space(*s)) {
        s++;
        n--;
    }
    while (n && is_space(s[n - 1]))
        n--;
    if (n == 0)
        return;
    char line[512], err[300];
    struct emu_config *cfg = L->cfg;
    if (cfg->ndev == EMU_MAX_DEVICES) {
        snprintf(line, sizeof line,
                 "tars-v4l2emu: %s: spec \"%.*s\": too many devices (max %d), ignored", where,
                 (int)(n > 200 ? 200 : n), s, EMU_MAX_DEVICES);
        L->report(L->ctx, line);
        return;
    }
    struct emu_dev_cfg *d = &cfg->dev[cfg->ndev];
    int rc = emu_config_parse_spec(s, n, cfg->ndev, d, err, sizeof err);
    if (rc == 0) {
        for (int i = 0; i < cfg->ndev; i++) {
            if (strcmp(cfg->dev[i].path, d->path) == 0) {
                snprintf(err, sizeof err, "path: \"%s\" is configured twice", d->path);
                cfg->dev[i].ok = 0; /* ambiguous: neither spec is used */
                d->ok = 0;
                rc = -EINVAL;
                break;
            }
        }
    }
    if (rc) {
        snprintf(line, sizeof line, "tars-v4l2emu: %s: bad spec \"%.*s\": %s", where,
                 (int)(n > 200 ? 200 : n), s, err);
        L->report(L->ctx, line);
        if (d->path[0] == '\0')
            return; /* nothing to fail opens of */
    }
    cfg->ndev++;
}

void emu_config_load(struct emu_config *cfg, const char *env_specs, const char *file_name,
                     const char *file_text, emu_config_report_fn report, void *ctx)
{
    struct loader L = {cfg, report, ctx};
    memset(cfg, 0, sizeof *cfg);
    cfg->scope_hash = fnv1a(fnv1a(14695981039346656037ULL, env_specs), file_name);

    if (env_specs) {
        const char *p = env_specs;
        for (;;) {
            const char *e = strchr(p, ';');
            size_t n = e ? (size_t)(e - p) : strlen(p);
            add_spec(&L, "TARS_V4L2EMU", p, n);
            if (!e)
                break;
            p = e + 1;
        }
    }
    if (file_text) {
        const char *p = file_text;
        int lineno = 0;
        while (*p) {
            const char *e = strchr(p, '\n');
            size_t n = e ? (size_t)(e - p) : strlen(p);
            lineno++;
            const char *s = p;
            size_t m = n;
            while (m && is_space(*s)) {
                s++;
                m--;
            }
            if (m && *s != '#') {
                char where[EMU_PATH_MAX + 64];
                snprintf(where, sizeof where, "TARS_V4L2EMU_CONFIG=%s line %d",
                         file_name ? file_name : "?", lineno);
                add_spec(&L, where, s, m);
            }
            if (!e)
                break;
            p = e + 1;
        }
    }
}

const struct emu_dev_cfg *emu_config_find(const struct emu_config *cfg, const char *path)
{
    for (int i = 0; i < cfg->ndev; i++)
        if (strcmp(cfg->dev[i].path, path) == 0)
            return &cfg->dev[i];
    return NULL;
}
