/* The master arm's USB transport: libusb's synchronous API on the master
 * thread. All transfers go through usb_io(), which returns 0 or -errno
 * mapped from LIBUSB_ERROR_*; the interrupt read carries the cycle timeout,
 * so a silent board is a -ETIMEDOUT within one cycle.
 *
 * A private libusb context per transport: no process-wide libusb state is
 * shared with other modules, and destroy tears it down completely. */
#include <errno.h>
#include <libusb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "master_internal.h"
#include "host_check.h"

typedef struct {
    master_transport_t t;
    libusb_context *ctx;
    libusb_device_handle *h;
    uint16_t vid, pid;
    char serial[64]; /* "" matches any */
    char spec[160];
} usb_t;

static int map_libusb(int r)
{
    switch (r) {
    case LIBUSB_SUCCESS:
        return 0;
    case LIBUSB_ERROR_IO:
        return -EIO;
    case LIBUSB_ERROR_INVALID_PARAM:
        return -EINVAL;
    case LIBUSB_ERROR_ACCESS:
        return -EACCES;
    case LIBUSB_ERROR_NO_DEVICE:
        return -ENODEV;
    case LIBUSB_ERROR_NOT_FOUND:
        return -ENOENT;
    case LIBUSB_ERROR_BUSY:
        return -EBUSY;
    case LIBUSB_ERROR_TIMEOUT:
        return -ETIMEDOUT;
    case LIBUSB_ERROR_OVERFLOW:
        return -EOVERFLOW;
    case LIBUSB_ERROR_PIPE:
        return -EPIPE;
    case LIBUSB_ERROR_INTERRUPTED:
        return -EINTR;
    case LIBUSB_ERROR_NO_MEM:
        return -ENOMEM;
    case LIBUSB_ERROR_NOT_SUPPORTED:
        return -ENOTSUP;
    default:
        return -EIO;
    }
}

/* The one choke point for USB transfers. setup == NULL: interrupt IN on
 * MASTER_USB_EP_IN; otherwise a control transfer {bmRequestType, bRequest,
 * wValue, wIndex} with buf as its data stage. Retries only on EINTR. */
typedef struct {
    uint8_t type, request;
    uint16_t value, index;
} usb_setup_t;

static int usb_io(usb_t *u, const usb_setup_t *setup, uint8_t *buf, int len, int *got,
                  unsigned timeout_ms)
{
    int r;
    *got = 0;
    do {
        if (setup) {
            r = libusb_control_transfer(u->h, setup->type, setup->request, setup->value,
                                        setup->index, buf, (uint16_t)len, timeout_ms);
            if (r >= 0) {
                *got = r;
                r = 0;
            }
        } else {
            r = libusb_interrupt_transfer(u->h, MASTER_USB_EP_IN, buf, len, got, timeout_ms);
        }
    } while (r == LIBUSB_ERROR_INTERRUPTED);
    return map_libusb(r);
}

static bool serial_matches(usb_t *u, libusb_device_handle *h,
                           const struct libusb_device_descriptor *d)
{
    if (!u->serial[0])
        return true;
    unsigned char s[128];
    if (!d->iSerialNumber)
        return false;
    int n = libusb_get_string_descriptor_ascii(h, d->iSerialNumber, s, sizeof(s));
    return n > 0 && (size_t)n == strlen(u->serial) && memcmp(s, u->serial, (size_t)n) == 0;
}

static void usb_close(master_transport_t *t)
{
    usb_t *u = (usb_t *)t;
    if (u->h) {
        libusb_release_interface(u->h, MASTER_USB_INTERFACE);
        libusb_close(u->h);
        u->h = NULL;
    }
}

static int usb_open(master_transport_t *t, char *err, size_t errlen)
{
    usb_t *u = (usb_t *)t;
    libusb_device **list = NULL;
    ssize_t n = libusb_get_device_list(u->ctx, &list);
    int rc = -ENODEV;
    if (n < 0) {
        rc = map_libusb((int)n);
        snprintf(err, errlen, "%s: list devices: %s", u->spec, strerror(-rc));
        return rc;
    }
    snprintf(err, errlen, "%s: no such device", u->spec);
    for (ssize_t i = 0; i < n && !u->h; i++) {
        struct libusb_device_descriptor d;
        if (libusb_get_device_descriptor(list[i], &d) != 0 || d.idVendor != u->vid ||
            d.idProduct != u->pid)
            continue;
        libusb_device_handle *h;
        int r = map_libusb(libusb_open(list[i], &h));
        if (r) {
            rc = r;
            char node[64], why[256];
            snprintf(node, sizeof node, "/dev/bus/usb/%03u/%03u", libusb_get_bus_number(list[i]),
                     libusb_get_device_address(list[i]));
            snprintf(err, errlen, "%s: open %s: %s", u->spec, node,
                     tars_open_error(node, -r, "plugdev", why, sizeof why));
            continue;
        }
        if (!serial_matches(u, h, &d)) {
            libusb_close(h);
            continue;
        }
        u->h = h;
    }
    libusb_free_device_list(list, 1);
    if (!u->h)
        return rc;

    rc = map_libusb(libusb_claim_interface(u->h, MASTER_USB_INTERFACE));
    if (rc) {
        snprintf(err, errlen, "%s: claim interface %d: %s", u->spec, MASTER_USB_INTERFACE,
                 strerror(-rc));
        libusb_close(u->h);
        u->h = NULL;
        return rc;
    }
    /* Identity: check the board speaks our packet before trusting a byte. */
    uint8_t id[MASTER_IDENTITY_LEN];
    int got;
    usb_setup_t s = {MASTER_REQ_TYPE_IN, MASTER_REQ_GET_IDENTITY, 0, 0};
    rc = usb_io(u, &s, id, sizeof(id), &got, 200);
    if (rc == 0 && master_identity_decode(id, (size_t)got, &t->identity) != 0)
        rc = -EPROTO;
    if (rc == 0 &&
        (t->identity.version != MASTER_PKT_VERSION || t->identity.num_joints != MASTER_JOINTS))
        rc = -EPROTO;
    if (rc) {
        snprintf(err, errlen, "%s: GET_IDENTITY: %s", u->spec,
                 rc == -EPROTO ? "not a TARS master-arm board (bad identity)" : strerror(-rc));
        usb_close(t);
        return rc;
    }
    t->have_identity = true;
    return 0;
}

static int usb_read(master_transport_t *t, uint8_t *buf, size_t cap, size_t *len, int timeout_ms)
{
    usb_t *u = (usb_t *)t;
    int got = 0;
    if (!u->h)
        return -ENODEV;
    /* A full 64-byte buffer: a board that sends more than a packet gives
     * LIBUSB_ERROR_OVERFLOW otherwise, and a short or long packet is better
     * reported as a protocol fault by the decoder. */
    int rc = usb_io(u, NULL, buf, (int)cap, &got, (unsigned)timeout_ms);
    *len = (size_t)got;
    return rc;
}

static void usb_destroy(master_transport_t *t)
{
    usb_t *u = (usb_t *)t;
    usb_close(t);
    if (u->ctx)
        libusb_exit(u->ctx);
    free(u);
}

/* spec: "VVVV:PPPP" or "VVVV:PPPP?serial=S" (hex ids). */
master_transport_t *master_usb_create(const char *spec, char *err, size_t errlen)
{
    unsigned vid, pid;
    int n = 0;
    if (sscanf(spec, "%4x:%4x%n", &vid, &pid, &n) != 2 || (spec[n] && spec[n] != '?')) {
        snprintf(err, errlen, "usb:%s: expected usb:VVVV:PPPP[?serial=S] with hex ids", spec);
        return NULL;
    }
    const char *q = spec + n;
    if (*q && strncmp(q, "?serial=", 8) != 0) {
        snprintf(err, errlen, "usb:%s: unknown option '%s' (only ?serial=)", spec, q + 1);
        return NULL;
    }
    usb_t *u = calloc(1, sizeof(*u));
    if (!u) {
        snprintf(err, errlen, "usb:%s: out of memory", spec);
        return NULL;
    }
    u->vid = (uint16_t)vid;
    u->pid = (uint16_t)pid;
    if (*q)
        snprintf(u->serial, sizeof(u->serial), "%s", q + 8);
    snprintf(u->spec, sizeof(u->spec), "usb:%s", spec);
    int r = libusb_init(&u->ctx);
    if (r) {
        snprintf(err, errlen, "%s: libusb_init: %s", u->spec, libusb_error_name(r));
        free(u);
        return NULL;
    }
    u->t.open = usb_open;
    u->t.read = usb_read;
    u->t.close = usb_close;
    u->t.destroy = usb_destroy;
    return &u->t;
}
