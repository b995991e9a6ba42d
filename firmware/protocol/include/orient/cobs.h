/* SPDX-License-Identifier: MIT */
/*
 * cobs.h - Consistent Overhead Byte Stuffing (Cheshire & Baker, IEEE/ACM Trans. Networking 7(2), 1999).
 *
 * The encoded form holds no 0x00 byte, so 0x00 can delimit frames on the wire (docs/PROTOCOL.md, "Framing").
 * Both functions work on bounded caller buffers, never write past cap, and never read past n.
 * The encoder writes the canonical form: a run of 254 non-zero bytes that ends the data gets no trailing 0x01.
 * The decoder also accepts that trailing 0x01.
 */
#ifndef ORIENT_COBS_H
#define ORIENT_COBS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Largest encoded length of n raw bytes (without delimiter): n + n/254 + 1. */
#define ORIENT_COBS_MAX_ENCODED(n) ((n) + (n) / 254u + 1u)

/* Encode n bytes of src into dst (no delimiter is written). *out_len gets the encoded length.
 * Returns ORIENT_OK, or ORIENT_ERANGE when cap is too small (dst then holds nothing usable). */
int orient_cobs_encode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len);

/* Decode n encoded bytes (one frame, delimiter excluded) into dst; dst may equal src (in-place decoding).
 * Returns ORIENT_OK, ORIENT_EINVAL for invalid COBS (empty input, a 0x00 byte, a block running past the end),
 * or ORIENT_ERANGE when the decoded data would exceed cap. */
int orient_cobs_decode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len);

#ifdef __cplusplus
}
#endif

#endif
