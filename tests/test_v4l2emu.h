/* Helpers and devices shared by the two files of the test_v4l2emu suite:
 * test_v4l2emu.c (conformance) and test_v4l2emu_faults.c (fault injection
 * and the image source). */
#ifndef TARS_TEST_V4L2EMU_H
#define TARS_TEST_V4L2EMU_H

#include <check.h>
#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <sys/time.h>
#include <linux/videodev2.h>

#include "pattern_code.h"

/* The fault-injection and image-source cameras, appended to the suite's
 * configuration (after the conformance cameras, so their bus_info numbers
 * stay as they were). TARS_TEST_IMAGES is tests/data/images. */
#define CAM_DROP_EVERY "/dev/video10"
#define CAM_DROP_RANDOM "/dev/video11"
#define CAM_LATE "/dev/video12"
#define CAM_ERROR "/dev/video13"
#define CAM_UNPLUG "/dev/video14"
#define CAM_SLOW "/dev/video15"
#define CAM_OUTPUT "/dev/video16"
#define CAM_IMAGE_PPM "/dev/video17"
#define CAM_IMAGE_JPEG "/dev/video18"
#define LATE_US 50000
#define JITTER_US 3000
#define SLOW_DQBUF_US 40000
#define UNPLUG_AFTER 10
#define REPLUG_MS 300
#define XSTR(x) #x
#define STR(x) XSTR(x)
#define TEST_FAULT_CONFIG                                                                          \
    CAM_DROP_EVERY "?fps=60&drop_every=3;" CAM_DROP_RANDOM "?fps=60&drop=0.5&seed=7;" CAM_LATE      \
                   "?fps=30&late_us=" STR(LATE_US) "&jitter_us=" STR(JITTER_US) "&seed=1;"          \
                   CAM_ERROR "?fps=60&error_every=4;" CAM_UNPLUG                                   \
                   "?fps=60&unplug_after=" STR(UNPLUG_AFTER) "&replug_after_ms=" STR(REPLUG_MS)    \
                   ";" CAM_SLOW "?fps=30&slow_dqbuf_us=" STR(SLOW_DQBUF_US) ";" CAM_OUTPUT          \
                   "?caps=output&name=out;" CAM_IMAGE_PPM                                          \
                   "?width=160&height=120&formats=RGB24,YUYV&source=image:" TARS_TEST_IMAGES       \
                   "/fruits_160x120.ppm;" CAM_IMAGE_JPEG                                           \
                   "?width=320&height=240&formats=RGB24&source=image:" TARS_TEST_IMAGES            \
                   "/fruits_320x240.jpg"

int xioctl(int fd, unsigned long req, void *arg);

/* ioctl that must fail with err */
#define ck_ioctl_err(fd, req, arg, err)                                                            \
    do {                                                                                           \
        errno = 0;                                                                                 \
        ck_assert_int_eq(xioctl(fd, req, arg), -1);                                                \
        ck_assert_int_eq(errno, err);                                                              \
    } while (0)
#define ck_ioctl_ok(fd, req, arg)                                                                  \
    ck_assert_msg(xioctl(fd, req, arg) == 0, #req ": %s", strerror(errno))

struct cam {
    int fd;
    struct v4l2_pix_format pix;
    uint32_t nbuf;
    void *map[8];
    size_t len[8];
};

void cam_open(struct cam *c, const char *path, int flags);
void cam_format(struct cam *c, uint32_t fourcc, uint32_t w, uint32_t h);
/* REQBUFS + QUERYBUF + mmap; queue them all when queue is set. */
void cam_buffers(struct cam *c, uint32_t n, int queue);
void cam_streamon(struct cam *c);
void cam_start(struct cam *c, const char *path, uint32_t fourcc, uint32_t w, uint32_t h,
               uint32_t nbuf, int flags);
/* STREAMOFF, munmap, REQBUFS 0, close: each must succeed. */
void cam_close(struct cam *c);
/* The frame code of buffer b, decoded from its pixels. */
int decode_code(const struct cam *c, const struct v4l2_buffer *b, struct tars_pcode *code);
int64_t tv_us(struct timeval tv);
/* Runs this binary in a probe mode; returns its exit status. */
int run_probe(const char *mode, const char *path, char **env, int *errfd);

TCase *v4l2emu_faults_tcase(void);
TCase *v4l2emu_image_tcase(void);

#endif
