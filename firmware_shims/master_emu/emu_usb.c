/* The DAQ board as an emulated usbfs device: libumockdev builds a fake
 * /sys/bus/usb device with our descriptors and routes every ioctl on
 * /dev/bus/usb/001/002 to handle_ioctl() below, in a worker thread of this
 * process. The server's libusb is the real one, so its Linux backend (sysfs
 * enumeration, SUBMITURB / REAPURBNDELAY / DISCARDURB, error mapping) is what
 * is tested, not a mock of libusb.
 *
 * The handler is a small model of the kernel's usbfs for one interface with
 * one interrupt IN endpoint: submitted IN URBs wait in `flying` until the
 * board has a packet due; control URBs complete at once; discarded URBs are
 * reaped with -ENOENT (what libusb expects after a timeout cancels them);
 * an unplugged device fails every ioctl with ENODEV, as usbfs does after a
 * disconnect. */
#include <errno.h>
#include <linux/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <umockdev.h>

#include "master_emu_internal.h"
#include "tars_time.h"

#define DEVNODE "/dev/bus/usb/001/002"

typedef struct {
    UMockdevTestbed *testbed;
    UMockdevIoctlBase *handler;
    GList *flying;    /* UMockdevIoctlData of interrupt IN URBs waiting for data */
    GList *done;      /* completed URBs, reaped first */
    char serial[64];
} usb_dev_t;

/* String descriptor `idx` as USB wants it: bLength, bDescriptorType 3, UTF-16LE. */
static size_t string_desc(const usb_dev_t *u, unsigned idx, uint8_t *out, size_t cap)
{
    const char *s = idx == 1 ? "TARS project" : idx == 2 ? "TARS master arm DAQ" : u->serial;
    if (idx == 0) { /* language ids: en-US */
        static const uint8_t langs[4] = {4, 3, 0x09, 0x04};
        size_t n = cap < 4 ? cap : 4;
        memcpy(out, langs, n);
        return n;
    }
    size_t len = 2 + 2 * strlen(s);
    if (len > 255)
        len = 255 & ~1u;
    uint8_t tmp[256] = {(uint8_t)len, 3};
    for (size_t i = 0; 2 + 2 * i < len; i++)
        tmp[2 + 2 * i] = (uint8_t)s[i];
    size_t n = cap < len ? cap : len;
    memcpy(out, tmp, n);
    return n;
}

/* Answers a control URB in place: buffer = 8-byte setup + data stage. Returns
 * the data length, or -EPIPE (a STALL, what a device does for a request it
 * does not know). */
static int control(master_emu_t *e, usb_dev_t *u, uint8_t *buf, int buflen)
{
    if (buflen < 8)
        return -EINVAL;
    uint8_t type = buf[0], req = buf[1];
    unsigned value = buf[2] | buf[3] << 8, length = buf[6] | buf[7] << 8;
    uint8_t *data = buf + 8;
    size_t cap = (size_t)buflen - 8 < length ? (size_t)buflen - 8 : length;
    if (type == MASTER_REQ_TYPE_IN && req == MASTER_REQ_GET_IDENTITY) {
        uint8_t id[MASTER_IDENTITY_LEN];
        master_identity_t ident;
        emu_board_identity(e->board, &ident);
        master_identity_encode(&ident, id);
        size_t n = cap < sizeof(id) ? cap : sizeof(id);
        memcpy(data, id, n);
        return (int)n;
    }
    if (type == 0x80 && req == 6 && (value >> 8) == 3) /* GET_DESCRIPTOR(STRING) */
        return (int)string_desc(u, value & 0xff, data, cap);
    return -EPIPE;
}

static void complete_urb(UMockdevIoctlClient *client, UMockdevIoctlData *arg, UMockdevIoctlData *urb_data)
{
    UMockdevIoctlData *ptr = umockdev_ioctl_data_resolve(arg, 0, sizeof(void *), NULL);
    umockdev_ioctl_data_set_ptr(ptr, 0, urb_data);
    umockdev_ioctl_data_unref(ptr);
    umockdev_ioctl_client_complete(client, 0, 0);
}

static gboolean handle_ioctl(UMockdevIoctlBase *base, UMockdevIoctlClient *client, gpointer user)
{
    master_emu_t *e = user;
    usb_dev_t *u = e->impl;
    gulong request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData *arg = umockdev_ioctl_client_get_arg(client);

    pthread_mutex_lock(&e->mu);
    if (emu_board_unplugged(e->board)) {
        /* usbfs after a disconnect (with REAP_AFTER_DISCONNECT): URBs in
         * flight complete with -ESHUTDOWN and can still be reaped; every
         * other call fails with ENODEV. Handing the URBs back, rather than
         * dropping them, keeps libusb's and umockdev's bookkeeping whole. */
        if ((request == USBDEVFS_REAPURB || request == USBDEVFS_REAPURBNDELAY) && (u->done || u->flying)) {
            for (GList *l = u->flying; l; l = l->next) {
                ((struct usbdevfs_urb *)((UMockdevIoctlData *)l->data)->data)->status = -ESHUTDOWN;
                ((struct usbdevfs_urb *)((UMockdevIoctlData *)l->data)->data)->actual_length = 0;
            }
            u->done = g_list_concat(u->done, u->flying);
            u->flying = NULL;
            UMockdevIoctlData *urb_data = u->done->data;
            u->done = g_list_delete_link(u->done, u->done);
            pthread_mutex_unlock(&e->mu);
            complete_urb(client, arg, urb_data);
            umockdev_ioctl_data_unref(urb_data);
            return TRUE;
        }
        pthread_mutex_unlock(&e->mu);
        umockdev_ioctl_client_complete(client, -1, ENODEV);
        return TRUE;
    }
    switch (request) {
    case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData *d = umockdev_ioctl_data_resolve(arg, 0, sizeof(guint32), NULL);
        *(guint32 *)d->data = USBDEVFS_CAP_NO_PACKET_SIZE_LIM | USBDEVFS_CAP_REAP_AFTER_DISCONNECT;
        umockdev_ioctl_data_unref(d);
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    }
    case USBDEVFS_CLAIMINTERFACE:
    case USBDEVFS_RELEASEINTERFACE:
    case USBDEVFS_SETINTERFACE:
    case USBDEVFS_CLEAR_HALT:
    case USBDEVFS_RESETEP:
    case USBDEVFS_RESET:
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    case USBDEVFS_GETDRIVER:
        /* Vendor-class interface: no kernel driver is bound. */
        umockdev_ioctl_client_complete(client, -1, ENODATA);
        break;
    case USBDEVFS_SUBMITURB: {
        UMockdevIoctlData *urb_data = umockdev_ioctl_data_resolve(arg, 0, sizeof(struct usbdevfs_urb), NULL);
        struct usbdevfs_urb *urb = (struct usbdevfs_urb *)urb_data->data;
        if (urb->type == USBDEVFS_URB_TYPE_CONTROL) {
            UMockdevIoctlData *buf = umockdev_ioctl_data_resolve(
                urb_data, G_STRUCT_OFFSET(struct usbdevfs_urb, buffer), (gsize)urb->buffer_length, NULL);
            int n = control(e, u, buf->data, urb->buffer_length);
            urb->status = n < 0 ? n : 0;
            urb->actual_length = n < 0 ? 0 : n;
            umockdev_ioctl_data_unref(buf);
            u->done = g_list_append(u->done, urb_data);
        } else if (urb->type == USBDEVFS_URB_TYPE_INTERRUPT && urb->endpoint == MASTER_USB_EP_IN &&
                   urb->buffer_length >= MASTER_PKT_LEN) {
            UMockdevIoctlData *buf = umockdev_ioctl_data_resolve(
                urb_data, G_STRUCT_OFFSET(struct usbdevfs_urb, buffer), (gsize)urb->buffer_length, NULL);
            umockdev_ioctl_data_unref(buf); /* resolved now so it syncs back on reap */
            u->flying = g_list_append(u->flying, urb_data);
        } else {
            umockdev_ioctl_data_unref(urb_data);
            pthread_mutex_unlock(&e->mu);
            umockdev_ioctl_client_complete(client, -1, EINVAL);
            return TRUE;
        }
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    }
    case USBDEVFS_REAPURB:
    case USBDEVFS_REAPURBNDELAY: {
        if (u->done) {
            UMockdevIoctlData *urb_data = u->done->data;
            u->done = g_list_delete_link(u->done, u->done);
            complete_urb(client, arg, urb_data);
            umockdev_ioctl_data_unref(urb_data);
            break;
        }
        uint8_t pkt[MASTER_PKT_LEN];
        if (u->flying && emu_board_next(e->board, tars_mono_us(), pkt)) {
            UMockdevIoctlData *urb_data = u->flying->data;
            u->flying = g_list_delete_link(u->flying, u->flying);
            struct usbdevfs_urb *urb = (struct usbdevfs_urb *)urb_data->data;
            UMockdevIoctlData *buf = umockdev_ioctl_data_resolve(
                urb_data, G_STRUCT_OFFSET(struct usbdevfs_urb, buffer), (gsize)urb->buffer_length, NULL);
            memcpy(buf->data, pkt, sizeof(pkt));
            umockdev_ioctl_data_unref(buf);
            urb->status = 0;
            urb->actual_length = MASTER_PKT_LEN;
            complete_urb(client, arg, urb_data);
            umockdev_ioctl_data_unref(urb_data);
            break;
        }
        umockdev_ioctl_client_complete(client, -1, EAGAIN);
        break;
    }
    case USBDEVFS_DISCARDURB: {
        /* The ioctl argument is the client's URB address itself; umockdev
         * hands it over as the pointer-sized value in arg->data. */
        gulong addr = (gulong) * (void **)arg->data;
        GList *l = u->flying;
        for (; l; l = l->next)
            if (((UMockdevIoctlData *)l->data)->client_addr == addr)
                break;
        if (!l) {
            umockdev_ioctl_client_complete(client, -1, EINVAL);
            break;
        }
        UMockdevIoctlData *urb_data = l->data;
        u->flying = g_list_delete_link(u->flying, l);
        ((struct usbdevfs_urb *)urb_data->data)->status = -ENOENT;
        ((struct usbdevfs_urb *)urb_data->data)->actual_length = 0;
        u->done = g_list_append(u->done, urb_data);
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    }
    default:
        pthread_mutex_unlock(&e->mu);
        return FALSE; /* umockdev answers ENOTTY */
    }
    pthread_mutex_unlock(&e->mu);
    return TRUE;
}

/* Device, configuration, interface and endpoint descriptors as the kernel
 * exposes them in sysfs "descriptors": vendor-class interface 0, interrupt
 * IN endpoint 0x81, 64-byte packets, bInterval 1 (1 ms at full speed). */
static char *device_description(uint16_t vid, uint16_t pid)
{
    return g_strdup_printf("P: /devices/pci0000:00/usb1/1-1\n"
                           "N: bus/usb/001/002\n"
                           "E: SUBSYSTEM=usb\n"
                           "E: DRIVER=usb\n"
                           "E: BUSNUM=001\n"
                           "E: DEVNUM=002\n"
                           "E: DEVNAME=" DEVNODE "\n"
                           "E: DEVTYPE=usb_device\n"
                           "A: busnum=1\\n\n"
                           "A: devnum=2\\n\n"
                           "A: bConfigurationValue=1\\n\n"
                           "A: speed=12\\n\n"
                           "H: descriptors=1201000200000040%02x%02x%02x%02x000101020301"
                           "09021900010100803209040000" "01ff00000007058103400001\n",
                           vid & 0xff, vid >> 8, pid & 0xff, pid >> 8);
}

static void usb_destroy(master_emu_t *e)
{
    usb_dev_t *u = e->impl;
    if (!u)
        return;
    if (u->testbed)
        umockdev_testbed_detach_ioctl(u->testbed, DEVNODE, NULL);
    g_list_free_full(u->flying, (GDestroyNotify)umockdev_ioctl_data_unref);
    g_list_free_full(u->done, (GDestroyNotify)umockdev_ioctl_data_unref);
    g_clear_object(&u->handler);
    g_clear_object(&u->testbed);
    free(u);
    e->impl = NULL;
}

master_emu_t *master_emu_usb_create(const emu_board_config_t *bc, uint16_t vid, uint16_t pid,
                                    const char *serial, char *err, size_t errlen)
{
    GError *gerr = NULL;
    char *desc = NULL;
    /* umockdev_in_mock_environment() only tells whether a testbed exists
     * yet; what matters here is whether this process's libc calls are
     * redirected, i.e. whether the preload library is loaded. */
    const char *preload = getenv("LD_PRELOAD");
    if (!preload || !strstr(preload, "umockdev-preload")) {
        snprintf(err, errlen, "master-emu: usb: not running under umockdev (run via umockdev-wrapper)");
        return NULL;
    }
    master_emu_t *e = master_emu_alloc(bc, err, errlen);
    if (!e)
        return NULL;
    usb_dev_t *u = calloc(1, sizeof(*u));
    if (!u) {
        snprintf(err, errlen, "master-emu: usb: out of memory");
        goto fail;
    }
    e->impl = u;
    e->destroy_impl = usb_destroy;
    snprintf(u->serial, sizeof(u->serial), "%s", serial ? serial : "EMU0001");
    snprintf(e->path, sizeof(e->path), "%s", DEVNODE);
    u->testbed = umockdev_testbed_new();
    u->handler = umockdev_ioctl_base_new();
    g_signal_connect(u->handler, "handle-ioctl", G_CALLBACK(handle_ioctl), e);
    /* Attach before adding: libusb may open the node as soon as it sees it. */
    if (!umockdev_testbed_attach_ioctl(u->testbed, DEVNODE, u->handler, &gerr)) {
        snprintf(err, errlen, "master-emu: usb: %s: attach ioctl handler: %s", DEVNODE, gerr->message);
        goto fail;
    }
    desc = device_description(vid, pid);
    if (!umockdev_testbed_add_from_string(u->testbed, desc, &gerr)) {
        snprintf(err, errlen, "master-emu: usb: %s: add device: %s", DEVNODE, gerr->message);
        goto fail;
    }
    g_free(desc);
    return e;
fail:
    g_free(desc);
    if (gerr)
        g_error_free(gerr);
    master_emu_destroy(e);
    return NULL;
}
