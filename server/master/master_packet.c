/* Sample packet and identity codec of the master-arm DAQ board; see
 * master_packet.h for the layout. */
#include "master_packet.h"

#include <errno.h>
#include <string.h>

#include "wire.h"

static void put16(uint8_t *b, uint16_t v)
{
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
}

static void put32(uint8_t *b, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        b[i] = (uint8_t)(v >> (8 * i));
}

static uint16_t get16(const uint8_t *b)
{
    return (uint16_t)(b[0] | (b[1] << 8));
}

static uint32_t get32(const uint8_t *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

void master_packet_encode(const master_packet_t *p, uint8_t out[MASTER_PKT_LEN])
{
    put16(out + 0, MASTER_PKT_MAGIC);
    out[2] = MASTER_PKT_VERSION;
    out[3] = MASTER_JOINTS;
    put16(out + 4, p->seq);
    put32(out + 6, p->device_us);
    for (int j = 0; j < MASTER_JOINTS; j++)
        put32(out + 10 + 4 * j, (uint32_t)p->counts[j]);
    put16(out + 34, p->buttons);
    out[36] = p->flags;
    out[37] = 0;
    put16(out + 38, wire_crc16(out, MASTER_PKT_LEN - 2));
}

int master_packet_decode(const uint8_t *buf, size_t len, master_packet_t *p)
{
    if (len != MASTER_PKT_LEN)
        return -EMSGSIZE;
    if (wire_crc16(buf, MASTER_PKT_LEN - 2) != get16(buf + 38))
        return -EBADMSG;
    if (get16(buf) != MASTER_PKT_MAGIC || buf[2] != MASTER_PKT_VERSION || buf[3] != MASTER_JOINTS)
        return -EPROTO;
    p->seq = get16(buf + 4);
    p->device_us = get32(buf + 6);
    for (int j = 0; j < MASTER_JOINTS; j++)
        p->counts[j] = (int32_t)get32(buf + 10 + 4 * j);
    p->buttons = get16(buf + 34);
    p->flags = buf[36];
    return 0;
}

/* Identity, 16 bytes: magic u16 | version u8 | num_joints u8 | firmware u16 |
 * rate_hz u16 | model char[8]. */
void master_identity_encode(const master_identity_t *id, uint8_t out[MASTER_IDENTITY_LEN])
{
    put16(out + 0, MASTER_PKT_MAGIC);
    out[2] = id->version;
    out[3] = id->num_joints;
    put16(out + 4, id->firmware);
    put16(out + 6, id->rate_hz);
    memset(out + 8, 0, 8);
    memcpy(out + 8, id->model, strnlen(id->model, 8));
}

int master_identity_decode(const uint8_t *buf, size_t len, master_identity_t *id)
{
    if (len < MASTER_IDENTITY_LEN)
        return -EMSGSIZE;
    if (get16(buf) != MASTER_PKT_MAGIC)
        return -EPROTO;
    id->version = buf[2];
    id->num_joints = buf[3];
    id->firmware = get16(buf + 4);
    id->rate_hz = get16(buf + 6);
    memcpy(id->model, buf + 8, 8);
    id->model[8] = '\0';
    return 0;
}
