/* The built-in frame source: eight colour bars whose hues start at the
 * device's `hue` (so the left and right cameras look different), darkening
 * towards the bottom; a marker that moves 8 px per frame (motion is visible
 * and a frozen stream is obvious); the frame counter in large digits; the
 * card name at the bottom. The code strip of pattern_code.h is stamped over
 * the top 16 rows by the producer, not here. */
#include "emu.h"
#include "frame_source.h"
#include "pattern_code.h"

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct pattern {
    uint32_t w, h;
    uint8_t *bg; /* the static part, drawn once per stream */
    char name[EMU_NAME_MAX];
};

static void hsv_to_rgb(int hue, int val, uint8_t out[3])
{
    /* full saturation; val 0..255 */
    int h = ((hue % 360) + 360) % 360;
    int sector = h / 60, f = (h % 60) * 255 / 60;
    int p = 0, q = val * (255 - f) / 255, t = val * f / 255, v = val;
    int r, g, b;
    switch (sector) {
    case 0:
        r = v, g = t, b = p;
        break;
    case 1:
        r = q, g = v, b = p;
        break;
    case 2:
        r = p, g = v, b = t;
        break;
    case 3:
        r = p, g = q, b = v;
        break;
    case 4:
        r = t, g = p, b = v;
        break;
    default:
        r = v, g = p, b = q;
        break;
    }
    out[0] = (uint8_t)r;
    out[1] = (uint8_t)g;
    out[2] = (uint8_t)b;
}

static void fill_rect(uint8_t *rgb, uint32_t w, uint32_t h, int x0, int y0, int x1, int y1,
                      uint8_t r, uint8_t g, uint8_t b)
{
    if (x0 < 0)
        x0 = 0;
    if (y0 < 0)
        y0 = 0;
    if (x1 > (int)w)
        x1 = (int)w;
    if (y1 > (int)h)
        y1 = (int)h;
    for (int y = y0; y < y1; y++) {
        uint8_t *row = rgb + (size_t)y * w * 3;
        for (int x = x0; x < x1; x++) {
            row[3 * x] = r;
            row[3 * x + 1] = g;
            row[3 * x + 2] = b;
        }
    }
}

static int pattern_start(void **self, const struct emu_dev_cfg *cfg, uint32_t w, uint32_t h)
{
    struct pattern *p = calloc(1, sizeof *p);
    if (!p)
        return -ENOMEM;
    p->w = w;
    p->h = h;
    p->bg = malloc((size_t)w * h * 3);
    if (!p->bg) {
        free(p);
        return -ENOMEM;
    }
    snprintf(p->name, sizeof p->name, "%s", cfg->name);

    for (uint32_t y = 0; y < h; y++) {
        int val = 255 - (int)(110 * y / h);
        uint8_t *row = p->bg + (size_t)y * w * 3;
        for (uint32_t x = 0; x < w; x++) {
            int bar = (int)(x * 8 / w);
            hsv_to_rgb(cfg->hue + bar * 45, val, row + 3 * x);
        }
    }
    /* name label, bottom left */
    int s = (int)(h / 120) > 1 ? (int)(h / 120) : 1;
    int tw = emu_font_text_width(p->name, s);
    int y0 = (int)h - (EMU_FONT_H + 2) * s - 4;
    fill_rect(p->bg, w, h, 4, y0, 4 + tw + 2 * s, y0 + (EMU_FONT_H + 2) * s, 0, 0, 0);
    emu_font_draw(p->bg, w, h, 4 + s, y0 + s, s, p->name, 255, 255, 255);
    *self = p;
    return 0;
}

static void pattern_render(void *self, const struct emu_frame_info *fi, uint8_t *rgb)
{
    struct pattern *p = self;
    uint32_t w = p->w, h = p->h;
    memcpy(rgb, p->bg, (size_t)w * h * 3);

    /* moving marker below the code strip: black-white-black, 8 px wide */
    int mx = (int)((fi->sequence * 8u) % w);
    int my0 = TARS_PCODE_ROWS, my1 = (int)h * 3 / 4;
    fill_rect(rgb, w, h, mx - 4, my0, mx + 4, my1, 0, 0, 0);
    fill_rect(rgb, w, h, mx - 2, my0, mx + 2, my1, 255, 255, 255);

    /* frame counter: as large as fits, white on black, centred */
    char text[16];
    snprintf(text, sizeof text, "%" PRIu32, fi->sequence);
    int s = (int)h / (EMU_FONT_H * 5);
    int n = (int)strlen(text);
    int fit = ((int)w - 16) / (n * 6 + 1);
    if (s > fit)
        s = fit;
    if (s < 1)
        s = 1;
    int tw = emu_font_text_width(text, s), th = EMU_FONT_H * s;
    int x0 = ((int)w - tw) / 2, y0 = ((int)h - th) / 2;
    fill_rect(rgb, w, h, x0 - s, y0 - s, x0 + tw + s, y0 + th + s, 0, 0, 0);
    emu_font_draw(rgb, w, h, x0, y0, s, text, 255, 255, 255);
}

static void pattern_stop(void *self)
{
    struct pattern *p = self;
    if (!p)
        return;
    free(p->bg);
    free(p);
}

const struct emu_source_ops emu_source_pattern = {
    .name = "pattern",
    .start = pattern_start,
    .render = pattern_render,
    .stop = pattern_stop,
};

static const struct emu_source_ops *const sources[] = {&emu_source_pattern, &emu_source_image,
                                                       &emu_source_scene};

const struct emu_source_ops *emu_source_lookup(const char *spec)
{
    size_t n = strcspn(spec, ":");
    for (size_t i = 0; i < sizeof sources / sizeof sources[0]; i++)
        if (strlen(sources[i]->name) == n && strncmp(sources[i]->name, spec, n) == 0)
            return sources[i];
    return NULL;
}
