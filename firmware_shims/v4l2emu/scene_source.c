/* The filmed-lab frame source (`source=scene`): the camera sees the
 * emulated PUMA at its ground-truth joint state at each frame's timestamp,
 * with the lab around it, through a ground-truth calibration
 * (docs/lab_scene.md). Spec keys: calib=, pose=, truth= (required), scene=,
 * noise=, seed=.
 *
 * The drawing is C++ (tars_render, tars_kin, OSMesa) in
 * libtars_lab_scene.so, which this file dlopens on the first scene stream.
 * So the emulator stays a small C library: processes that never film a
 * scene never load C++, GL or OpenCV, and a host that does gets them in
 * one private (RTLD_LOCAL) namespace. The plugin is looked for in
 * TARS_LAB_SCENE_PLUGIN (a path), else beside this library (both are built
 * into build/lib/).
 *
 * One plugin scene (with its own GL context) per stream, created in start
 * and used only on this device's producer thread, as the plugin requires. */
#include "emu.h"
#include "frame_source.h"

#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "lab_scene.h"

struct plugin {
    tars_lab_scene_create_fn create;
    tars_lab_scene_render_fn render;
    tars_lab_scene_destroy_fn destroy;
    char err[PATH_MAX + 200];
};

static struct plugin plugin; /* the library is process-wide; loaded once, never closed */
static pthread_once_t plugin_once = PTHREAD_ONCE_INIT;

static void plugin_load(void)
{
    char path[PATH_MAX];
    const char *env = getenv("TARS_LAB_SCENE_PLUGIN");
    if (env && *env) {
        snprintf(path, sizeof path, "%s", env);
    } else {
        Dl_info info;
        if (!dladdr((void *)&plugin_load, &info) || !info.dli_fname) {
            snprintf(plugin.err, sizeof plugin.err, "cannot locate libtars_v4l2emu.so (dladdr)");
            return;
        }
        snprintf(path, sizeof path, "%s", info.dli_fname);
        char *slash = strrchr(path, '/');
        size_t dir = slash ? (size_t)(slash - path + 1) : 0;
        snprintf(path + dir, sizeof path - dir, "libtars_lab_scene.so");
    }
    /* RTLD_NOW: a missing symbol fails here, once, with a message, rather
     * than killing the host in the middle of a frame. */
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(plugin.err, sizeof plugin.err, "dlopen: %s", e ? e : path);
        return;
    }
    plugin.create = (tars_lab_scene_create_fn)dlsym(h, "tars_lab_scene_create");
    plugin.render = (tars_lab_scene_render_fn)dlsym(h, "tars_lab_scene_render");
    plugin.destroy = (tars_lab_scene_destroy_fn)dlsym(h, "tars_lab_scene_destroy");
    if (!plugin.create || !plugin.render || !plugin.destroy) {
        snprintf(plugin.err, sizeof plugin.err, "%s: not a lab scene plugin (tars_lab_scene_*)", path);
        plugin.create = NULL;
    }
}

/* The reason the stream sends nothing, in the producer's format; the
 * producer then stays quiet (-ECANCELED). */
static int report(const struct emu_dev_cfg *cfg, const char *why)
{
    char line[EMU_PATH_MAX + PATH_MAX + 400];
    int n = snprintf(line, sizeof line,
                     "tars-v4l2emu: %s: source \"scene\": %s; streaming no frames\n", cfg->path, why);
    if (n > (int)sizeof line)
        n = (int)sizeof line;
    (void)!write(2, line, (size_t)n);
    return -ECANCELED;
}

static int scene_start(void **self, const struct emu_dev_cfg *cfg, uint32_t width, uint32_t height)
{
    pthread_once(&plugin_once, plugin_load);
    if (!plugin.create)
        return report(cfg, plugin.err);
    struct tars_lab_scene_cfg sc = {
        .calib = cfg->calib,
        .pose = cfg->pose,
        .truth = cfg->truth,
        .scene = cfg->scene,
        .width = width,
        .height = height,
        .noise_sigma = cfg->noise,
        .marker = cfg->marker,
        /* Each camera its own noise, as two sensors have. */
        .seed = cfg->seed * 1000003u + (uint64_t)cfg->index,
    };
    char err[PATH_MAX + 300];
    err[0] = '\0';
    struct tars_lab_scene *s = plugin.create(&sc, err, sizeof err);
    if (!s)
        return report(cfg, err);
    *self = s;
    return 0;
}

static void scene_render(void *self, const struct emu_frame_info *fi, uint8_t *rgb)
{
    /* A frame the plugin could not complete still shows the room (and the
     * producer stamps its code), which is what a user should see. */
    (void)plugin.render(self, fi->timestamp_us, fi->sequence, rgb);
}

static void scene_stop(void *self)
{
    if (self)
        plugin.destroy(self);
}

const struct emu_source_ops emu_source_scene = {
    .name = "scene",
    .start = scene_start,
    .render = scene_render,
    .stop = scene_stop,
};
