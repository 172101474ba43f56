/* tars-capture-probe — opens a stereo pair of cameras, captures for a while
 * with a publisher that takes every pair (optionally sleeping to play a slow
 * publisher), and prints what was negotiated and measured. A lab tool for
 * real cameras and the shortest complete example of the capture API.
 *
 *   tars-capture-probe --left v4l2:/dev/video0 --right v4l2:/dev/video1 --seconds 5
 */
#include "camera.h"
#include "tars_time.h"
#include "stereo_capture.h"

#include <errno.h>
#include <getopt.h>
#include <linux/videodev2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void usage(FILE *out, const char *argv0)
{
    fprintf(out,
            "usage: %s [options]\n"
            "Captures from two V4L2 cameras through server/capture and prints the\n"
            "negotiated formats, pairing and per-stage timing.\n"
            "  --left SPEC        left camera (default v4l2:/dev/video0)\n"
            "  --right SPEC       right camera (default v4l2:/dev/video1)\n"
            "  --size WxH         frame size (default 640x480)\n"
            "  --fps N            frame rate asked (default 30)\n"
            "  --format LIST      preference, e.g. YUYV,MJPG,GREY,RGB3 (default)\n"
            "  --buffers N        mmap buffers per camera (default 4)\n"
            "  --tolerance-us N   pairing tolerance (default half a frame period)\n"
            "  --seconds N        how long to capture (default 5)\n"
            "  --publish-ms N     sleep this long per pair, as a slow publisher would (default 0)\n"
            "  -h, --help         this text\n",
            argv0);
}

static int parse_formats(const char *list, uint32_t *out)
{
    int n = 0;
    const char *p = list;
    while (*p && n < CAMERA_MAX_FOURCC - 1) {
        const char *end = strchr(p, ',');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (len < 1 || len > 4)
            return -EINVAL;
        char c[4] = {' ', ' ', ' ', ' '};
        memcpy(c, p, len);
        out[n++] = v4l2_fourcc(c[0], c[1], c[2], c[3]);
        p += len + (end ? 1 : 0);
    }
    out[n] = 0;
    return n > 0 ? 0 : -EINVAL;
}

static void print_camera(const camera_t *cam)
{
    camera_format_t f;
    camera_get_format(cam, &f);
    camera_stats_t s;
    camera_get_stats(cam, &s);
    char fc[5];
    printf("%s camera %s: %s %ux%u stride %u, %u buffers of %zu bytes, driver %.2f fps\n",
           camera_name(cam), camera_spec(cam), camera_fourcc_str(f.fourcc, fc), f.width, f.height,
           f.stride, f.buffers, f.frame_bytes, f.fps);
    printf("  state %s, frames %lld, error frames %lld, sequence gaps %lld, clock fallbacks %lld, "
           "%.2f fps measured\n",
           camera_state_name(s.state), (long long)s.frames, (long long)s.error_frames,
           (long long)s.sequence_gaps, (long long)s.clock_fallbacks, s.fps);
}

static void print_timing(const char *what, const stereo_timing_t *t)
{
    printf("  %-18s last %6lld us  mean %8.1f us  max %6lld us  (%lld samples)\n", what,
           (long long)t->last_us, t->mean_us, (long long)t->max_us, (long long)t->count);
}

int main(int argc, char **argv)
{
    const char *left_spec = "v4l2:/dev/video0", *right_spec = "v4l2:/dev/video1";
    camera_config_t cfg;
    camera_config_default(&cfg);
    stereo_config_t scfg;
    stereo_config_default(&scfg);
    double seconds = 5;
    long publish_ms = 0;
    static const struct option opts[] = {{"left", required_argument, NULL, 'l'},
                                         {"right", required_argument, NULL, 'r'},
                                         {"size", required_argument, NULL, 's'},
                                         {"fps", required_argument, NULL, 'f'},
                                         {"format", required_argument, NULL, 'F'},
                                         {"buffers", required_argument, NULL, 'b'},
                                         {"tolerance-us", required_argument, NULL, 't'},
                                         {"seconds", required_argument, NULL, 'S'},
                                         {"publish-ms", required_argument, NULL, 'p'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    int c;
    argv[0] = (char *)"tars-capture-probe"; /* usage and getopt name the tool, not its path */
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'l':
            left_spec = optarg;
            break;
        case 'r':
            right_spec = optarg;
            break;
        case 's':
            if (sscanf(optarg, "%ux%u", &cfg.width, &cfg.height) != 2) {
                fprintf(stderr, "tars-capture-probe: --size %s: expected WxH\n", optarg);
                return 2;
            }
            break;
        case 'f':
            cfg.fps = (uint32_t)strtoul(optarg, NULL, 10);
            break;
        case 'F':
            if (parse_formats(optarg, cfg.fourcc) != 0) {
                fprintf(stderr,
                        "tars-capture-probe: --format %s: expected fourccs like YUYV,MJPG\n",
                        optarg);
                return 2;
            }
            break;
        case 'b':
            cfg.buffers = (uint32_t)strtoul(optarg, NULL, 10);
            break;
        case 't':
            scfg.tolerance_us = strtoll(optarg, NULL, 10);
            break;
        case 'S':
            seconds = strtod(optarg, NULL);
            break;
        case 'p':
            publish_ms = strtol(optarg, NULL, 10);
            break;
        case 'h':
            usage(stdout, argv[0]);
            return 0;
        default:
            usage(stderr, argv[0]);
            return 2;
        }
    }

    char err[256];
    camera_t *left = camera_create("left", left_spec, &cfg, err, sizeof err);
    if (!left) {
        fprintf(stderr, "tars-capture-probe: %s\n", err);
        return 1;
    }
    camera_t *right = camera_create("right", right_spec, &cfg, err, sizeof err);
    if (!right) {
        fprintf(stderr, "tars-capture-probe: %s\n", err);
        camera_destroy(left);
        return 1;
    }
    stereo_capture_t *sc = stereo_capture_create(left, right, &scfg, err, sizeof err);
    if (!sc) {
        fprintf(stderr, "tars-capture-probe: %s\n", err);
        camera_destroy(left);
        camera_destroy(right);
        return 1;
    }

    int64_t end_us = tars_mono_us() + (int64_t)(seconds * 1e6);
    int rc = 0;
    while (tars_mono_us() < end_us) {
        const stereo_pair_t *p;
        int r = stereo_capture_wait(sc, 1000, &p);
        if (r == -ETIMEDOUT)
            continue;
        if (r) {
            fprintf(stderr, "tars-capture-probe: waiting for a pair: %s\n", strerror(-r));
            rc = 1;
            break;
        }
        if (publish_ms > 0) {
            struct timespec nap = {publish_ms / 1000, (publish_ms % 1000) * 1000000L};
            while (nanosleep(&nap, &nap) != 0 && errno == EINTR)
                ;
        }
        stereo_capture_release(sc, p);
    }
    stereo_capture_stop(sc);

    stereo_stats_t st;
    stereo_capture_stats(sc, &st);
    print_camera(left);
    print_camera(right);
    printf(
        "pairs %lld (taken %lld, dropped %lld), unpaired left %lld right %lld, tolerance %lld us\n",
        (long long)st.pairs, (long long)st.taken, (long long)st.dropped, (long long)st.unpaired[0],
        (long long)st.unpaired[1], (long long)st.tolerance_us);
    printf("skew last %lld us, max |skew| %lld us\n", (long long)st.skew_us_last,
           (long long)st.skew_us_max);
    print_timing("copy (per image)", &st.copy);
    print_timing("dequeue->ready", &st.dequeue_to_ready);
    print_timing("capture->ready", &st.capture_to_ready);
    if (st.error)
        printf("last capture error: %s\n", st.error_msg);

    stereo_capture_destroy(sc);
    camera_destroy(left);
    camera_destroy(right);
    return rc;
}
