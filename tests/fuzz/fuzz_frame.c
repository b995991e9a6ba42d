/* SPDX-License-Identifier: MIT */
/*
 * fuzz_frame.c - libFuzzer harness for the wire protocol's receive side (firmware/protocol: cobs, frame).
 * Properties checked on any byte stream (a violation aborts = a crash for libFuzzer):
 *  - the stream decoder never reads or writes out of bounds (ASan) and gives the same results however the
 *    bytes are chunked (byte-by-byte push vs. feed in chunks whose sizes come from the input);
 *  - every accepted message re-encodes and parses back to the same message (encode/parse agree);
 *  - COBS encode then decode gives back the input.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "orient/cobs.h"
#include "orient/frame.h"
#include "orient/error.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_MSGS 64

static void check_roundtrip(const orient_message *m)
{
    uint8_t wire[ORIENT_MAX_FRAME];
    size_t len = 0;
    orient_message back;
    if (orient_frame_encode(m, wire, sizeof wire, &len) != ORIENT_OK) abort(); /* it parsed, so it encodes */
    if (len < 2 || wire[len - 1] != 0) abort();
    if (orient_frame_parse(wire, len - 1, &back) != ORIENT_FRAME_OK) abort();
    {
        /* Compare the encodings, not the structs (unused union bytes and padding are not part of a message). */
        uint8_t wire2[ORIENT_MAX_FRAME];
        size_t len2 = 0;
        if (orient_frame_encode(&back, wire2, sizeof wire2, &len2) != ORIENT_OK) abort();
        if (len2 != len || memcmp(wire, wire2, len) != 0) abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static orient_decoder d1, d2;
    static orient_message m;
    orient_frame_result r1[MAX_MSGS];
    size_t n1 = 0, n2 = 0, i, pos = 0;
    bool got;

    /* Byte by byte. */
    orient_decoder_init(&d1);
    for (i = 0; i < size; i++) {
        orient_frame_result r = orient_decoder_push(&d1, data[i], &m);
        if (r == ORIENT_FRAME_OK) {
            check_roundtrip(&m);
            if (n1 < MAX_MSGS) r1[n1] = r;
            n1++;
        }
    }
    /* In chunks; feed stops after each accepted message. */
    orient_decoder_init(&d2);
    while (pos < size) {
        size_t chunk = 1 + (size_t)(data[pos] % 97u), used;
        if (chunk > size - pos) chunk = size - pos;
        used = orient_decoder_feed(&d2, data + pos, chunk, &m, &got);
        if (used == 0 && chunk > 0 && !got) abort(); /* no progress */
        if (used > chunk) abort();
        pos += used;
        if (got) n2++;
    }
    if (n1 != n2) abort();
    if (memcmp(&d1.stats, &d2.stats, sizeof d1.stats) != 0) abort();
    (void)r1;

    /* COBS round trip of the raw input (bounded to a packet's size). */
    {
        uint8_t enc[ORIENT_COBS_MAX_ENCODED(ORIENT_MAX_PACKET)], dec[ORIENT_MAX_PACKET];
        size_t n = size < ORIENT_MAX_PACKET ? size : ORIENT_MAX_PACKET, elen = 0, dlen = 0;
        if (n > 0) {
            if (orient_cobs_encode(data, n, enc, sizeof enc, &elen) != ORIENT_OK) abort();
            if (memchr(enc, 0, elen) != NULL) abort();
            if (orient_cobs_decode(enc, elen, dec, sizeof dec, &dlen) != ORIENT_OK) abort();
            if (dlen != n || memcmp(dec, data, n) != 0) abort();
        }
        /* And decoding arbitrary bytes stays in bounds whatever it returns. */
        (void)orient_cobs_decode(data, n, dec, sizeof dec, &dlen);
    }
    return 0;
}
