/* server/dist/70-tars.rules under the real udev rule engine: `udevadm test`
 * on devices emulated by umockdev (tests/data/udev/ umockdev files: sysfs
 * attributes as a camera, a USB-serial adapter and the DAQ show them), with
 * Debian's own rules (60-persistent-*, 50-udev-default) around ours. Each
 * run is in a private mount namespace whose /etc/udev/rules.d holds only
 * our file and whose /dev and /run are tmpfs, so nothing reaches the
 * host and no run sees another's udev database. Checks:
 * the stable names by serial, the group and mode, and that other cameras,
 * the metadata node and other USB devices get none of it.
 * Limits (docs/bring-up.md): the serials are the file's placeholders, and
 * udevadm test shows the rules' decisions, not a kernel event. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <check.h>
#include "check_main.h"

#if !defined(TARS_UDEV_DATA) || !defined(TARS_RULES)
#error "TARS_UDEV_DATA and TARS_RULES must be defined by the build"
#endif

static char out[65536];

/* udevadm test on the emulated device at sysfs path `dev` of `file`. */
static void udev_test(const char *file, const char *dev)
{
    char rules[] = "/tmp/tars-udev-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(rules));
    char cmd[4096];
    snprintf(cmd, sizeof cmd,
             "cp %s %s/ && mkdir %s/dev && unshare -m sh -c 'mount --bind %s /etc/udev/rules.d && "
             /* a tmpfs /dev with the host's devpts (umockdev needs openpty) and null */
             "mount --rbind /dev %s/dev && mount -t tmpfs tmpfs /dev && mkdir /dev/pts && "
             "mount --rbind %s/dev/pts /dev/pts && ln -s pts/ptmx /dev/ptmx && touch /dev/null && "
             "mount --bind %s/dev/null /dev/null && mount -t tmpfs tmpfs /run && "
             "umockdev-run --device %s/%s -- udevadm test %s' 2>&1",
             TARS_RULES, rules, rules, rules, rules, rules, rules, TARS_UDEV_DATA, file, dev);
    FILE *p = popen(cmd, "r");
    ck_assert_ptr_nonnull(p);
    size_t n = fread(out, 1, sizeof out - 1, p);
    out[n] = '\0';
    int rc = pclose(p);
    snprintf(cmd, sizeof cmd, "rm -rf %s", rules);
    if (system(cmd)) { /* leftover temp dir */ }
    ck_assert_msg(rc == 0 && strstr(out, "Reading rules file: /etc/udev/rules.d/70-tars.rules"),
                  "udevadm test %s (exit %d):\n%.1500s", file, rc, out);
}

/* A line of the output that has both parts. */
static int has_line(const char *a, const char *b)
{
    for (const char *l = out; l && *l; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : NULL) {
        const char *e = strchr(l, '\n');
        size_t len = e ? (size_t)(e - l) : strlen(l);
        char line[1024];
        snprintf(line, sizeof line, "%.*s", (int)(len < 1023 ? len : 1023), l);
        if (strstr(line, a) && strstr(line, b))
            return 1;
    }
    return 0;
}

#define CAM "/sys/devices/pci0000:00/0000:00:14.0/usb1/"

START_TEST(cameras_by_serial)
{
    udev_test("left_camera.umockdev", CAM "1-1/1-1:1.0/video4linux/video0");
    ck_assert_msg(has_line("70-tars.rules:", "LINK 'tars/left'"), "%s", out);
    ck_assert_msg(has_line("70-tars.rules:", "GROUP 44"), "%s", out); /* video */
    ck_assert_msg(has_line("70-tars.rules:", "MODE 0660"), "%s", out);
    ck_assert(!strstr(out, "tars/right"));
    udev_test("right_camera.umockdev", CAM "1-4/1-4:1.0/video4linux/video2");
    ck_assert_msg(has_line("70-tars.rules:", "LINK 'tars/right'"), "%s", out);
    ck_assert(!strstr(out, "tars/left"));
}
END_TEST

START_TEST(other_cameras_and_metadata_nodes_get_no_name)
{
    udev_test("other_camera.umockdev", CAM "1-1/1-1:1.0/video4linux/video0");
    ck_assert_msg(!strstr(out, "tars/"), "%.1500s", strstr(out, "tars/") ? strstr(out, "tars/") - 200 : out);
    /* UVC's second node (index 1) is metadata: it must not take the name. */
    udev_test("left_camera_metadata.umockdev", CAM "1-1/1-1:1.0/video4linux/video1");
    ck_assert_msg(!strstr(out, "tars/left"), "%s", out);
}
END_TEST

START_TEST(robot_adapter_by_id_serial)
{
    udev_test("robot_adapter.umockdev", CAM "1-2/1-2:1.0/ttyUSB0/tty/ttyUSB0");
    ck_assert_msg(strstr(out, "ID_SERIAL=FTDI_FT232R_USB_UART_TARSROBOT"), "%s", out);
    ck_assert_msg(has_line("70-tars.rules:", "LINK 'tars/robot'"), "%s", out);
    ck_assert_msg(has_line("70-tars.rules:", "GROUP 20"), "%s", out); /* dialout */
}
END_TEST

START_TEST(daq_board_gets_group_access)
{
    udev_test("daq.umockdev", CAM "1-3");
    ck_assert_msg(has_line("70-tars.rules:", "GROUP 46"), "%s", out); /* plugdev */
    ck_assert_msg(has_line("70-tars.rules:", "MODE 0660"), "%s", out);
    ck_assert_msg(has_line("70-tars.rules:", "LINK 'tars/master'"), "%s", out);
    /* Another USB device (the camera's own usb_device node): no DAQ rule. */
    udev_test("left_camera.umockdev", CAM "1-1");
    ck_assert_msg(!strstr(out, "tars/master") && !has_line("70-tars.rules:", "GROUP"), "%s",
                  out);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("udev");
    TCase *tc = tcase_create("rules");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, cameras_by_serial);
    tcase_add_test(tc, other_cameras_and_metadata_nodes_get_no_name);
    tcase_add_test(tc, robot_adapter_by_id_serial);
    tcase_add_test(tc, daq_board_gets_group_access);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
