/* Malformed LCM datagrams for tests: the LC02 (short) and LC03 (fragment)
 * packets an attacker on the lab network can send without any key, built
 * byte by byte and sent over real UDP multicast to an LCM URL's group. */
#ifndef TARS_TEST_LCM_ATTACK_H
#define TARS_TEST_LCM_ATTACK_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lcm_attack lcm_attack_t;

/* A sender for "udpm://GROUP:PORT?..." (only group and port are read).
 * NULL on failure (err names the reason). */
lcm_attack_t *lcm_attack_create(const char *url, char *err, size_t errlen);
void lcm_attack_destroy(lcm_attack_t *a);

/* One datagram of exactly these bytes. 0 or -errno. */
int lcm_attack_send_raw(lcm_attack_t *a, const void *bytes, size_t len);

/* n datagrams in as few system calls as the kernel takes (sendmmsg):
 * bytes[i] of lens[i]; a flood's sender. 0 or -errno. */
int lcm_attack_send_batch(lcm_attack_t *a, const void *const *bytes, const size_t *lens, int n);

/* Writes an LC02 datagram into out (at least 8 + channel + NUL + len
 * bytes); returns its length. For lcm_attack_send_batch. */
size_t lcm_attack_make_lc02(uint8_t *out, uint32_t seqno, const char *channel, const void *payload,
                            size_t len);

/* An LC02 datagram: magic, seqno, channel with its NUL, payload. */
int lcm_attack_send_lc02(lcm_attack_t *a, uint32_t seqno, const char *channel, const void *payload,
                         size_t len);

/* An LC03 fragment with these header fields as given (no checks); the
 * channel and its NUL are written before the data only when channel != NULL
 * (LCM puts them in fragment 0). */
int lcm_attack_send_lc03(lcm_attack_t *a, uint32_t seqno, uint32_t msg_size,
                         uint32_t fragment_offset, uint16_t fragment_no, uint16_t fragments_in_msg,
                         const char *channel, const void *data, size_t len);

/* The whole catalogue, aimed at `channel`: the fragment-offset overflow of
 * LCM 1.3.1 (fragment 0 of a 2-fragment message, 1000 bytes, then fragment
 * 1 at offset 0xFFFFFF00), its variants, and LC02/LC03 packets with bad
 * sizes, bad fragment counts and bad channel names. seqno_base makes each
 * call's messages new to the receivers. Returns the number of datagrams
 * sent, or -errno. */
int lcm_attack_barrage(lcm_attack_t *a, const char *channel, uint32_t seqno_base);

#ifdef __cplusplus
}
#endif

#endif
