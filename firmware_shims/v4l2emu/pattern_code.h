/* The machine-readable code that tars-v4l2emu stamps into the top 16 rows of
 * every frame: the frame's V4L2 sequence and its capture timestamp, so a
 * consumer (the server's pairer, the client, a test) can check which frame it
 * holds after any number of copies, conversions or a JPEG round trip.
 *
 * Layout (docs/v4l2emu.md has the picture and a test vector):
 *   - 128 cells in two bands: band 0 is rows 0..7, band 1 rows 8..15, 64 cells
 *     each, left to right from x = 0. Cell c is in band c / 64, column c % 64.
 *   - Cell width cw = 8 * (width / 512) for width >= 512 (whole 8x8 JPEG
 *     blocks, so any JPEG quality keeps them), else (width / 64) rounded down
 *     to even (>= 2 for the minimum width 128). Columns right of 64 * cw in
 *     the top 16 rows are mid grey.
 *   - White cell = 1, black = 0. The 128 bits are 16 bytes sent MSB first:
 *     magic 0xC0DE (2 bytes, big-endian), sequence (4, BE), timestamp in
 *     microseconds of CLOCK_MONOTONIC (8, BE, the buffer's struct timeval as
 *     tv_sec * 1000000 + tv_usec), CRC-16/CCITT-FALSE of the 14 bytes before
 *     it (poly 0x1021, init 0xFFFF, no reflection, no final xor).
 *
 * Header-only (static inline), C11, no dependencies beyond libc. */
#ifndef TARS_PATTERN_CODE_H
#define TARS_PATTERN_CODE_H

#include <errno.h>
#include <stddef.h>
#include <stdint.h>

#define TARS_PCODE_ROWS 16
#define TARS_PCODE_BAND_ROWS 8
#define TARS_PCODE_CELLS_PER_BAND 64
#define TARS_PCODE_BITS 128
#define TARS_PCODE_BYTES 16
#define TARS_PCODE_MAGIC 0xC0DEu

/* The V4L2 fourccs (same values as linux/videodev2.h) of the raw layouts the
 * decoder reads. */
#define TARS_PCODE_FOURCC(a, b, c, d)                                                              \
    ((uint32_t)(a) | ((uint32_t)(b) << 8) | ((uint32_t)(c) << 16) | ((uint32_t)(d) << 24))
#define TARS_PCODE_FMT_RGB24 TARS_PCODE_FOURCC('R', 'G', 'B', '3')
#define TARS_PCODE_FMT_GREY TARS_PCODE_FOURCC('G', 'R', 'E', 'Y')
#define TARS_PCODE_FMT_YUYV TARS_PCODE_FOURCC('Y', 'U', 'Y', 'V')

struct tars_pcode {
    uint32_t sequence;
    int64_t timestamp_us;
};

static inline uint32_t tars_pcode_cell_width(uint32_t width)
{
    if (width >= 512)
        return 8 * (width / 512);
    return (width / 64) & ~1u;
}

static inline uint16_t tars_pcode_crc16(const uint8_t *p, size_t n)
{
    uint16_t crc = 0xFFFF;
    for (size_t i = 0; i < n; i++) {
        crc ^= (uint16_t)(p[i] << 8);
        for (int b = 0; b < 8; b++)
            crc = (uint16_t)((crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1);
    }
    return crc;
}

/* The 16 bytes of the code for (sequence, timestamp_us). */
static inline void tars_pcode_pack(uint32_t sequence, int64_t timestamp_us,
                                   uint8_t out[TARS_PCODE_BYTES])
{
    uint64_t ts = (uint64_t)timestamp_us;
    out[0] = (uint8_t)(TARS_PCODE_MAGIC >> 8);
    out[1] = (uint8_t)TARS_PCODE_MAGIC;
    for (int i = 0; i < 4; i++)
        out[2 + i] = (uint8_t)(sequence >> (24 - 8 * i));
    for (int i = 0; i < 8; i++)
        out[6 + i] = (uint8_t)(ts >> (56 - 8 * i));
    uint16_t crc = tars_pcode_crc16(out, 14);
    out[14] = (uint8_t)(crc >> 8);
    out[15] = (uint8_t)crc;
}

/* Checks magic and CRC; fills *out. Returns 0 or -EBADMSG. */
static inline int tars_pcode_unpack(const uint8_t in[TARS_PCODE_BYTES], struct tars_pcode *out)
{
    if (((unsigned)in[0] << 8 | in[1]) != TARS_PCODE_MAGIC)
        return -EBADMSG;
    if (tars_pcode_crc16(in, 14) != ((unsigned)in[14] << 8 | in[15]))
        return -EBADMSG;
    uint32_t seq = 0;
    uint64_t ts = 0;
    for (int i = 0; i < 4; i++)
        seq = seq << 8 | in[2 + i];
    for (int i = 0; i < 8; i++)
        ts = ts << 8 | in[6 + i];
    out->sequence = seq;
    out->timestamp_us = (int64_t)ts;
    return 0;
}

/* Draws the code into rows 0..15 of a packed RGB24 image (stride in bytes).
 * Requires width >= 128 and height >= 16; does nothing otherwise. */
static inline void tars_pcode_draw_rgb24(uint8_t *rgb, uint32_t width, uint32_t height,
                                         size_t stride, uint32_t sequence, int64_t timestamp_us)
{
    uint32_t cw = tars_pcode_cell_width(width);
    uint8_t bytes[TARS_PCODE_BYTES];
    if (cw < 2 || height < TARS_PCODE_ROWS)
        return;
    tars_pcode_pack(sequence, timestamp_us, bytes);
    for (uint32_t y = 0; y < TARS_PCODE_ROWS; y++) {
        uint8_t *row = rgb + (size_t)y * stride;
        uint32_t band = y / TARS_PCODE_BAND_ROWS;
        for (uint32_t x = 0; x < width; x++) {
            uint32_t col = x / cw;
            uint8_t v = 128;
            if (col < TARS_PCODE_CELLS_PER_BAND) {
                uint32_t c = band * TARS_PCODE_CELLS_PER_BAND + col;
                v = (bytes[c / 8] >> (7 - c % 8)) & 1 ? 255 : 0;
            }
            row[3 * x] = row[3 * x + 1] = row[3 * x + 2] = v;
        }
    }
}

/* Reads the code back from a raw RGB24, GREY or YUYV buffer (fourcc as in
 * V4L2; bytesperline 0 means tightly packed). For MJPEG, decompress first
 * (e.g. TurboJPEG to GREY) and pass the result. Each cell is sampled as the
 * mean luma of its central part, thresholded at 128, so mild blur, noise or
 * compression do not matter. Returns 0, -EINVAL (bad arguments: unknown
 * format, too small image or buffer) or -EBADMSG (no valid code: wrong magic
 * or CRC, e.g. an image that is not from the emulator). */
static inline int tars_pcode_decode(const void *buf, size_t len, uint32_t fourcc, uint32_t width,
                                    uint32_t height, uint32_t bytesperline, struct tars_pcode *out)
{
    const uint8_t *p = (const uint8_t *)buf;
    uint32_t bpp;
    if (fourcc == TARS_PCODE_FMT_RGB24)
        bpp = 3;
    else if (fourcc == TARS_PCODE_FMT_GREY)
        bpp = 1;
    else if (fourcc == TARS_PCODE_FMT_YUYV)
        bpp = 2;
    else
        return -EINVAL;
    uint32_t cw = tars_pcode_cell_width(width);
    if (!buf || !out || cw < 2 || height < TARS_PCODE_ROWS)
        return -EINVAL;
    if (bytesperline == 0)
        bytesperline = width * bpp;
    if (bytesperline < width * bpp ||
        len < (size_t)bytesperline * (TARS_PCODE_ROWS - 1) + width * bpp)
        return -EINVAL;

    uint8_t bytes[TARS_PCODE_BYTES] = {0};
    uint32_t x_in = cw / 4; /* skip the outer quarter of a cell on each side */
    for (uint32_t c = 0; c < TARS_PCODE_BITS; c++) {
        uint32_t band = c / TARS_PCODE_CELLS_PER_BAND, col = c % TARS_PCODE_CELLS_PER_BAND;
        uint32_t x0 = col * cw + x_in, x1 = col * cw + cw - x_in;
        uint32_t y0 = band * TARS_PCODE_BAND_ROWS + 2, y1 = y0 + 4;
        uint32_t sum = 0, n = 0;
        for (uint32_t y = y0; y < y1; y++) {
            const uint8_t *row = p + (size_t)y * bytesperline;
            for (uint32_t x = x0; x < x1; x++) {
                if (bpp == 3)
                    sum += (row[3 * x] + 2u * row[3 * x + 1] + row[3 * x + 2]) / 4;
                else if (bpp == 2)
                    sum += row[2 * x]; /* Y of YUYV */
                else
                    sum += row[x];
                n++;
            }
        }
        if (sum >= 128 * n)
            bytes[c / 8] |= (uint8_t)(0x80 >> (c % 8));
    }
    return tars_pcode_unpack(bytes, out);
}

#endif
