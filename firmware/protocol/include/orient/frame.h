/* SPDX-License-Identifier: MIT */
/*
 * frame.h - Orient wire protocol v1 messages: packet encode, packet parse and an incremental stream decoder
 * (docs/PROTOCOL.md is the specification; tests/vectors/protocol/ holds the shared test vectors).
 *
 * frame on the wire = COBS(header body crc) 0x00; header = version:u8 type:u8 seq:u16 timestamp_us:u64;
 * crc = CRC-32 (zlib) over header+body; all little-endian; floats IEEE-754 binary32 (float, whatever
 * orient_real is). Portable C99: no OS headers, no heap; every buffer is bounded.
 */
#ifndef ORIENT_FRAME_H
#define ORIENT_FRAME_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ORIENT_PROTOCOL_VERSION 1
#define ORIENT_HEADER_LEN 12
#define ORIENT_CRC_LEN 4
#define ORIENT_MIN_PACKET (ORIENT_HEADER_LEN + ORIENT_CRC_LEN)
#define ORIENT_MAX_PACKET 250
#define ORIENT_MAX_BODY (ORIENT_MAX_PACKET - ORIENT_MIN_PACKET) /* 234 */
#define ORIENT_MAX_ENCODED 252 /* most bytes a receiver takes between delimiters (COBS(250) is 251) */
#define ORIENT_MAX_FRAME 252   /* most bytes an encoded frame takes on the wire, delimiter included */
#define ORIENT_TEXT_MAX 200
#define ORIENT_STATUS_LEN 48

typedef enum {
    ORIENT_MSG_ORIENTATION = 0x01,
    ORIENT_MSG_SAMPLE = 0x02,
    ORIENT_MSG_STATUS = 0x03,
    ORIENT_MSG_COMMAND = 0x10,
    ORIENT_MSG_REPLY = 0x11,
    ORIENT_MSG_TEXT = 0x12
} orient_msg_type;

/* ORIENTATION content bits. */
enum { ORIENT_OUT_EULER = 1u << 0, ORIENT_OUT_BIAS = 1u << 1, ORIENT_OUT_STD = 1u << 2, ORIENT_OUT_ALL = 7u };
/* SAMPLE content bits. */
enum { ORIENT_SAMPLE_GYRO = 1u << 0, ORIENT_SAMPLE_ACC = 1u << 1, ORIENT_SAMPLE_MAG = 1u << 2 };

typedef struct {
    uint8_t version; /* ORIENT_PROTOCOL_VERSION when encoding (the encoder writes the field as given) */
    uint8_t type;    /* orient_msg_type */
    uint16_t seq;
    uint64_t timestamp_us;
} orient_msg_header;

typedef struct {
    uint8_t content; /* ORIENT_OUT_* */
    uint8_t mode;    /* 0 gyro, 1 6d, 2 9d */
    uint16_t flags;  /* ORIENT_AHRS_* */
    float q[4];      /* w, x, y, z */
    float euler[3];  /* roll, pitch, yaw (rad), if EULER */
    float bias[3];   /* rad/s, if BIAS */
    float std[2];    /* inclination, heading (rad), if STD */
} orient_msg_orientation;

typedef struct {
    uint8_t content; /* ORIENT_SAMPLE_* */
    float gyr[3], acc[3], mag[3];
} orient_msg_sample;

typedef struct {
    uint32_t uptime_ms;
    float sample_rate_hz, output_rate_hz;
    uint32_t samples, dropped_samples, missed_interrupts, tx_dropped_frames, cmd_crc_errors, cmd_rejected,
        bus_errors;
    uint16_t est_flags;
    uint8_t mode, streaming;
    uint8_t fw_version[3];
} orient_msg_status;

typedef struct {
    uint8_t cmd;
    uint8_t nargs;
    uint8_t args[ORIENT_MAX_BODY - 1];
} orient_msg_command;

typedef struct {
    uint8_t cmd, status;
    uint16_t cmd_seq;
    uint8_t ndata;
    uint8_t data[ORIENT_MAX_BODY - 4];
} orient_msg_reply;

typedef struct {
    uint8_t len;
    char text[ORIENT_TEXT_MAX + 1]; /* NUL-terminated after decoding; the wire carries no terminator */
} orient_msg_text;

typedef struct {
    orient_msg_header h;
    union {
        orient_msg_orientation orientation;
        orient_msg_sample sample;
        orient_msg_status status;
        orient_msg_command command;
        orient_msg_reply reply;
        orient_msg_text text;
    } u;
} orient_message;

/* Why a frame was dropped (docs/PROTOCOL.md, "Receiving": the checks run in this order). */
typedef enum {
    ORIENT_FRAME_NONE = -1, /* no frame completed by this byte (or an empty frame, which is ignored) */
    ORIENT_FRAME_OK = 0,
    ORIENT_FRAME_OVERSIZE,
    ORIENT_FRAME_BAD_COBS,
    ORIENT_FRAME_BAD_LENGTH,
    ORIENT_FRAME_BAD_CRC,
    ORIENT_FRAME_BAD_VERSION,
    ORIENT_FRAME_UNKNOWN_TYPE
} orient_frame_result;

const char *orient_frame_result_name(orient_frame_result r);

/* Body length for an ORIENTATION/SAMPLE content byte; 0 when a reserved bit is set. */
size_t orient_orientation_body_len(uint8_t content);
size_t orient_sample_body_len(uint8_t content);

/* Serialize m's body (per m->h.type) into body (ORIENT_MAX_BODY bytes). *len gets the body length.
 * Returns ORIENT_OK, or ORIENT_EINVAL for an unknown type, reserved content bits, or an over-long text/args. */
int orient_body_encode(const orient_message *m, uint8_t *body, size_t *len);

/* Build the packet from a header and a ready body, COBS-encode it and append the 0x00 delimiter.
 * Returns ORIENT_OK, ORIENT_EINVAL (body too long), or ORIENT_ERANGE (cap too small; ORIENT_MAX_FRAME always fits). */
int orient_frame_encode_body(const orient_msg_header *h, const uint8_t *body, size_t body_len, uint8_t *out,
                             size_t cap, size_t *out_len);

/* orient_body_encode + orient_frame_encode_body. */
int orient_frame_encode(const orient_message *m, uint8_t *out, size_t cap, size_t *out_len);

/* Parse a COBS-decoded packet (header+body+crc): checks 3-7 of "Receiving". m is filled only on ORIENT_FRAME_OK. */
orient_frame_result orient_packet_parse(const uint8_t *pkt, size_t n, orient_message *m);

/* Parse one frame (the bytes between two delimiters, not empty): checks 1-7. */
orient_frame_result orient_frame_parse(const uint8_t *enc, size_t n, orient_message *m);

typedef struct {
    uint32_t ok, bad_cobs, bad_crc, bad_version, unknown_type, bad_length, oversize;
    uint32_t garbage_bytes; /* bytes of all dropped frames, delimiters not counted */
} orient_decoder_stats;

/* Incremental stream decoder: feed bytes as they arrive, in any chunking. */
typedef struct {
    uint8_t buf[ORIENT_MAX_ENCODED];
    size_t len;      /* bytes of the current frame buffered so far */
    uint32_t extra;  /* bytes of an oversize frame beyond the buffer */
    orient_decoder_stats stats;
} orient_decoder;

void orient_decoder_init(orient_decoder *d);

/* One byte. Returns ORIENT_FRAME_NONE while a frame is incomplete; at a delimiter ending a non-empty frame, the
 * frame's result (counted in d->stats); on ORIENT_FRAME_OK, msg holds the message. */
orient_frame_result orient_decoder_push(orient_decoder *d, uint8_t byte, orient_message *msg);

/* Up to n bytes, stopping right after the first accepted message: returns the bytes consumed; *got is true when
 * msg holds a message. Call again with the rest. */
size_t orient_decoder_feed(orient_decoder *d, const uint8_t *data, size_t n, orient_message *msg, bool *got);

#ifdef __cplusplus
}
#endif

#endif
