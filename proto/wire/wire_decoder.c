/* Streaming frame decoder: COBS is undone byte by byte as data arrives, so
 * the caller's buffer only ever holds one unstuffed body and the decoder
 * works on any chunking of the stream (1 byte at a time from a UART ISR, or
 * 4 KiB reads from a tty). Resynchronisation is free with COBS: the next
 * 0x00 ends whatever came before, so garbage costs at most the one frame it
 * is glued to. */
#include "wire.h"

#include <errno.h>
#include <string.h>

void wire_decoder_reset(wire_decoder_t *d)
{
    d->len = 0;
    d->raw = 0;
    d->left = 0;
    d->zero_due = false;
    d->overflow = false;
}

void wire_decoder_init(wire_decoder_t *d, uint8_t *buf, size_t cap)
{
    memset(&d->stats, 0, sizeof(d->stats));
    d->buf = buf;
    d->cap = cap;
    wire_decoder_reset(d);
}

static void drop(wire_decoder_t *d, uint32_t *counter)
{
    (*counter)++;
    d->stats.resyncs++;
    d->stats.bytes_dropped += (uint32_t)d->raw;
}

static void append(wire_decoder_t *d, uint8_t c)
{
    if (d->len >= d->cap) {
        /* Longer than any frame we could hold: not ours (or two frames whose
         * delimiter was lost). Keep counting bytes, drop at the delimiter. */
        d->overflow = true;
        return;
    }
    d->buf[d->len++] = c;
}

/* A delimiter arrived: judge the frame. Returns 1 when msg holds a frame. */
static int end_of_frame(wire_decoder_t *d, wire_msg_t *msg)
{
    int rc = 0;
    if (d->raw == 0)
        return 0; /* back-to-back delimiters: idle line or a sender's flush */
    if (d->overflow) {
        drop(d, &d->stats.length_errors);
    } else if (d->left != 0) {
        /* The last code byte promised more data than arrived: a truncated
         * frame, or a 0x00 of line noise in the middle of one. */
        drop(d, &d->stats.framing_errors);
    } else {
        switch (wire_parse_body(d->buf, d->len, msg)) {
        case 0:
            d->stats.frames_ok++;
            rc = 1;
            break;
        case -EBADMSG:
            drop(d, &d->stats.crc_errors);
            break;
        case -EPROTO:
            drop(d, &d->stats.version_errors);
            break;
        case -ENOMSG:
            drop(d, &d->stats.type_errors);
            break;
        default:
            drop(d, &d->stats.length_errors);
            break;
        }
    }
    wire_decoder_reset(d);
    return rc;
}

int wire_decoder_feed(wire_decoder_t *d, const uint8_t *data, size_t len, size_t *used,
                      wire_msg_t *msg)
{
    for (size_t i = 0; i < len; i++) {
        uint8_t c = data[i];
        if (c == 0) {
            if (end_of_frame(d, msg)) {
                *used = i + 1;
                return 1;
            }
            continue;
        }
        d->raw++;
        if (d->overflow)
            continue;
        if (d->left == 0) {
            /* c is a COBS code byte: the block it opens holds c-1 data bytes.
             * The zero implied by the previous block is only real if another
             * block follows, so it is written lazily here. */
            if (d->zero_due)
                append(d, 0);
            d->zero_due = (c != 0xFF);
            d->left = (uint8_t)(c - 1);
        } else {
            append(d, c);
            d->left--;
        }
    }
    *used = len;
    return 0;
}
