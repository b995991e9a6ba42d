/* SPDX-License-Identifier: MIT */
/*
 * cobs.c - COBS encode/decode (see cobs.h). Each block is a code byte c followed by c-1 non-zero data bytes;
 * c < 0xFF means a zero follows the block (except after the last block), c == 0xFF means 254 bytes, no zero.
 */
#include "orient/cobs.h"
#include "orient/error.h"

int orient_cobs_encode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len)
{
    size_t code_at = 0; /* where the current block's code byte goes */
    size_t w = 1;       /* next data byte position */
    uint8_t code = 1;

    *out_len = 0;
    if (cap < 1) return ORIENT_ERANGE;
    for (size_t i = 0; i < n; i++) {
        if (src[i] != 0) {
            if (w >= cap) return ORIENT_ERANGE;
            dst[w++] = src[i];
            code++;
        }
        if (src[i] == 0 || code == 0xFF) {
            dst[code_at] = code;
            code = 1;
            /* A full block at the very end of the data is the last block: no empty block after it. */
            if (src[i] != 0 && i + 1 == n) {
                *out_len = w;
                return ORIENT_OK;
            }
            if (w >= cap) return ORIENT_ERANGE;
            code_at = w++;
        }
    }
    dst[code_at] = code;
    *out_len = w;
    return ORIENT_OK;
}

int orient_cobs_decode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len)
{
    size_t r = 0, w = 0;

    *out_len = 0;
    if (n == 0) return ORIENT_EINVAL;
    while (r < n) {
        uint8_t code = src[r];
        if (code == 0 || (size_t)code > n - r) return ORIENT_EINVAL;
        r++;
        /* In-place decoding is safe: w never overtakes r (each block loses its code byte). */
        for (uint8_t k = 1; k < code; k++) {
            uint8_t b = src[r++];
            if (b == 0) return ORIENT_EINVAL;
            if (w >= cap) return ORIENT_ERANGE;
            dst[w++] = b;
        }
        if (code != 0xFF && r < n) {
            if (w >= cap) return ORIENT_ERANGE;
            dst[w++] = 0;
        }
    }
    *out_len = w;
    return ORIENT_OK;
}
