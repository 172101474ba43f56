/* Shared between the signing and verifying halves of tars_auth; not an API. */
#ifndef TARS_AUTH_INTERNAL_H
#define TARS_AUTH_INTERNAL_H

#include "auth.h"

/* The authentication header as located in raw LCM bytes. */
typedef struct {
    int64_t fingerprint;
    int32_t key_id;
    int64_t counter;
    int64_t sign_utime;
    char sender[AUTH_SENDER_MAX + 1];
    size_t mac_offset; /* where the 32 MAC bytes start */
    size_t header_end; /* first payload byte */
} auth_header_t;

uint64_t auth_be64(const uint8_t *p);
uint32_t auth_be32(const uint8_t *p);
bool auth_sender_ok(const char *s, size_t n);

/* 0, or -EBADMSG with a static reason in *why. Reads only the header. */
int auth_parse_header(const uint8_t *b, size_t len, auth_header_t *h, const char **why);

void auth_compute_mac(const uint8_t key[AUTH_KEY_BYTES], const char *channel, const uint8_t *b,
                      size_t len, size_t mac_offset, uint8_t out[AUTH_MAC_BYTES]);

#endif
