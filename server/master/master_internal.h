/* Inside the master module: the transport interface (USB or serial) and
 * the fault/dead-man state machine. Not for other modules. */
#ifndef TARS_MASTER_INTERNAL_H
#define TARS_MASTER_INTERNAL_H

#include "master.h"

/* One way to reach the board. All device I/O of a transport goes through
 * its read(); open()/close() bracket one connection (re-run on reconnect). */
typedef struct master_transport master_transport_t;
struct master_transport {
    /* 0, or -errno with a one-line reason in err (-ENODEV: not present). */
    int (*open)(master_transport_t *t, char *err, size_t errlen);
    /* One packet into buf[cap]: 0 and *len, -ETIMEDOUT after timeout_ms,
     * -ENODEV when the device went away, -EBADMSG for a framing error,
     * another -errno for a transfer error. */
    int (*read)(master_transport_t *t, uint8_t *buf, size_t cap, size_t *len, int timeout_ms);
    void (*close)(master_transport_t *t);
    void (*destroy)(master_transport_t *t);
    bool have_identity;
    master_identity_t identity;
};

/* spec after "usb:" / "serial:". NULL with a reason in err. */
master_transport_t *master_usb_create(const char *spec, char *err, size_t errlen);
master_transport_t *master_serial_create(const char *spec, char *err, size_t errlen);

/* ---- state machine (master_state.c), pure and single-threaded ---- */

typedef struct {
    master_calib_t cal;
    int link;
    bool armed;       /* live output allowed: enable pressed after the last release */
    bool enable_prev; /* enable bit of the previous intact packet */
    bool have_prev;   /* a previous intact packet exists in this session */
    uint16_t prev_seq;
    uint32_t seq; /* unwrapped */
    uint32_t prev_dev_us;
    int64_t device_us; /* unwrapped */
    double prev_q[MASTER_JOINTS];
    bool have_held;
    master_sample_t held; /* what a holding sample shows */
    master_fault_t latched;
} master_sm_t;

void master_sm_init(master_sm_t *sm, const master_calib_t *cal);
/* A new connection: forget the board's seq and clock, CONNECTING, disarmed. */
void master_sm_new_session(master_sm_t *sm);
/* An intact packet (CRC and framing good). Fills *out. */
void master_sm_on_packet(master_sm_t *sm, const master_packet_t *p, int64_t now_us,
                         master_sample_t *out);
/* A transport-level fault (timeout, unplug, CRC, ...). Fills *out (held). */
void master_sm_on_fault(master_sm_t *sm, master_fault_t f, int64_t now_us, master_sample_t *out);

#endif
