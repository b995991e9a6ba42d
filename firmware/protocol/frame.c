/* SPDX-License-Identifier: MIT */
/*
 * frame.c - Orient wire protocol v1 packets and the incremental stream decoder (see frame.h, docs/PROTOCOL.md).
 * Fields are written byte by byte in little-endian order, so the code is independent of the host's byte order.
 */
#include "orient/frame.h"

#include "orient/cobs.h"
#include "orient/crc32.h"
#include "orient/error.h"

/* ------------------------------------------------------------------------------------------ byte access */
typedef union {
    float f;
    uint32_t u;
} f32_bits; /* type punning through a union is defined in C99 (6.5.2.3, footnote 82) */

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)((v >> (8 * i)) & 0xFFu);
}

static void put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)((v >> (8 * i)) & 0xFFu);
}

static void put_f32(uint8_t *p, float v)
{
    f32_bits b;
    b.f = v;
    put_u32(p, b.u);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t get_u64(const uint8_t *p)
{
    return (uint64_t)get_u32(p) | ((uint64_t)get_u32(p + 4) << 32);
}

static float get_f32(const uint8_t *p)
{
    f32_bits b;
    b.u = get_u32(p);
    return b.f;
}

static size_t put_f32s(uint8_t *p, const float *v, size_t k)
{
    for (size_t i = 0; i < k; i++) put_f32(p + 4 * i, v[i]);
    return 4 * k;
}

static size_t get_f32s(const uint8_t *p, float *v, size_t k)
{
    for (size_t i = 0; i < k; i++) v[i] = get_f32(p + 4 * i);
    return 4 * k;
}

/* ------------------------------------------------------------------------------------------ layouts */
const char *orient_frame_result_name(orient_frame_result r)
{
    switch (r) {
    case ORIENT_FRAME_NONE: return "none";
    case ORIENT_FRAME_OK: return "ok";
    case ORIENT_FRAME_OVERSIZE: return "oversize";
    case ORIENT_FRAME_BAD_COBS: return "bad COBS";
    case ORIENT_FRAME_BAD_LENGTH: return "bad length";
    case ORIENT_FRAME_BAD_CRC: return "bad CRC";
    case ORIENT_FRAME_BAD_VERSION: return "bad version";
    case ORIENT_FRAME_UNKNOWN_TYPE: return "unknown type";
    }
    return "invalid result";
}

size_t orient_orientation_body_len(uint8_t content)
{
    if (content & ~ORIENT_OUT_ALL) return 0;
    return 20u + ((content & ORIENT_OUT_EULER) ? 12u : 0u) + ((content & ORIENT_OUT_BIAS) ? 12u : 0u) +
           ((content & ORIENT_OUT_STD) ? 8u : 0u);
}

size_t orient_sample_body_len(uint8_t content)
{
    if (content & ~7u) return 0;
    return 2u + ((content & ORIENT_SAMPLE_GYRO) ? 12u : 0u) + ((content & ORIENT_SAMPLE_ACC) ? 12u : 0u) +
           ((content & ORIENT_SAMPLE_MAG) ? 12u : 0u);
}

int orient_body_encode(const orient_message *m, uint8_t *body, size_t *len)
{
    size_t n = 0;
    *len = 0;
    switch (m->h.type) {
    case ORIENT_MSG_ORIENTATION: {
        const orient_msg_orientation *o = &m->u.orientation;
        if (orient_orientation_body_len(o->content) == 0) return ORIENT_EINVAL;
        body[0] = o->content;
        body[1] = o->mode;
        put_u16(body + 2, o->flags);
        n = 4 + put_f32s(body + 4, o->q, 4);
        if (o->content & ORIENT_OUT_EULER) n += put_f32s(body + n, o->euler, 3);
        if (o->content & ORIENT_OUT_BIAS) n += put_f32s(body + n, o->bias, 3);
        if (o->content & ORIENT_OUT_STD) n += put_f32s(body + n, o->std, 2);
        break;
    }
    case ORIENT_MSG_SAMPLE: {
        const orient_msg_sample *s = &m->u.sample;
        if (orient_sample_body_len(s->content) == 0) return ORIENT_EINVAL;
        body[0] = s->content;
        body[1] = 0;
        n = 2;
        if (s->content & ORIENT_SAMPLE_GYRO) n += put_f32s(body + n, s->gyr, 3);
        if (s->content & ORIENT_SAMPLE_ACC) n += put_f32s(body + n, s->acc, 3);
        if (s->content & ORIENT_SAMPLE_MAG) n += put_f32s(body + n, s->mag, 3);
        break;
    }
    case ORIENT_MSG_STATUS: {
        const orient_msg_status *s = &m->u.status;
        put_u32(body + 0, s->uptime_ms);
        put_f32(body + 4, s->sample_rate_hz);
        put_f32(body + 8, s->output_rate_hz);
        put_u32(body + 12, s->samples);
        put_u32(body + 16, s->dropped_samples);
        put_u32(body + 20, s->missed_interrupts);
        put_u32(body + 24, s->tx_dropped_frames);
        put_u32(body + 28, s->cmd_crc_errors);
        put_u32(body + 32, s->cmd_rejected);
        put_u32(body + 36, s->bus_errors);
        put_u16(body + 40, s->est_flags);
        body[42] = s->mode;
        body[43] = s->streaming;
        body[44] = s->fw_version[0];
        body[45] = s->fw_version[1];
        body[46] = s->fw_version[2];
        body[47] = 0;
        n = ORIENT_STATUS_LEN;
        break;
    }
    case ORIENT_MSG_COMMAND: {
        const orient_msg_command *c = &m->u.command;
        if (c->nargs > sizeof c->args) return ORIENT_EINVAL;
        body[0] = c->cmd;
        for (size_t i = 0; i < c->nargs; i++) body[1 + i] = c->args[i];
        n = 1u + c->nargs;
        break;
    }
    case ORIENT_MSG_REPLY: {
        const orient_msg_reply *r = &m->u.reply;
        if (r->ndata > sizeof r->data) return ORIENT_EINVAL;
        body[0] = r->cmd;
        body[1] = r->status;
        put_u16(body + 2, r->cmd_seq);
        for (size_t i = 0; i < r->ndata; i++) body[4 + i] = r->data[i];
        n = 4u + r->ndata;
        break;
    }
    case ORIENT_MSG_TEXT: {
        const orient_msg_text *t = &m->u.text;
        if (t->len > ORIENT_TEXT_MAX) return ORIENT_EINVAL;
        for (size_t i = 0; i < t->len; i++) body[i] = (uint8_t)t->text[i];
        n = t->len;
        break;
    }
    default:
        return ORIENT_EINVAL;
    }
    *len = n;
    return ORIENT_OK;
}

int orient_frame_encode_body(const orient_msg_header *h, const uint8_t *body, size_t body_len, uint8_t *out,
                             size_t cap, size_t *out_len)
{
    uint8_t pkt[ORIENT_MAX_PACKET];
    size_t n, enc;
    int rc;

    *out_len = 0;
    if (body_len > ORIENT_MAX_BODY) return ORIENT_EINVAL;
    pkt[0] = h->version;
    pkt[1] = h->type;
    put_u16(pkt + 2, h->seq);
    put_u64(pkt + 4, h->timestamp_us);
    for (size_t i = 0; i < body_len; i++) pkt[ORIENT_HEADER_LEN + i] = body[i];
    n = ORIENT_HEADER_LEN + body_len;
    put_u32(pkt + n, orient_crc32(0, pkt, n));
    n += ORIENT_CRC_LEN;
    if (cap < 1) return ORIENT_ERANGE;
    rc = orient_cobs_encode(pkt, n, out, cap - 1, &enc);
    if (rc != ORIENT_OK) return rc;
    out[enc] = 0;
    *out_len = enc + 1;
    return ORIENT_OK;
}

int orient_frame_encode(const orient_message *m, uint8_t *out, size_t cap, size_t *out_len)
{
    uint8_t body[ORIENT_MAX_BODY];
    size_t len;
    int rc = orient_body_encode(m, body, &len);
    *out_len = 0;
    if (rc != ORIENT_OK) return rc;
    return orient_frame_encode_body(&m->h, body, len, out, cap, out_len);
}

/* ------------------------------------------------------------------------------------------ parsing */
/* Check 7 of "Receiving": the body matches its type's layout. */
static bool body_layout_ok(uint8_t type, const uint8_t *body, size_t n)
{
    switch (type) {
    case ORIENT_MSG_ORIENTATION: return n >= 1 && orient_orientation_body_len(body[0]) == n;
    case ORIENT_MSG_SAMPLE: return n >= 1 && orient_sample_body_len(body[0]) == n;
    case ORIENT_MSG_STATUS: return n == ORIENT_STATUS_LEN;
    case ORIENT_MSG_COMMAND: return n >= 1;
    case ORIENT_MSG_REPLY: return n >= 4;
    case ORIENT_MSG_TEXT: return n <= ORIENT_TEXT_MAX;
    default: return false;
    }
}

static bool type_known(uint8_t type)
{
    return type == ORIENT_MSG_ORIENTATION || type == ORIENT_MSG_SAMPLE || type == ORIENT_MSG_STATUS ||
           type == ORIENT_MSG_COMMAND || type == ORIENT_MSG_REPLY || type == ORIENT_MSG_TEXT;
}

static void body_decode(uint8_t type, const uint8_t *b, size_t n, orient_message *m)
{
    switch (type) {
    case ORIENT_MSG_ORIENTATION: {
        orient_msg_orientation *o = &m->u.orientation;
        size_t off = 4;
        o->content = b[0];
        o->mode = b[1];
        o->flags = get_u16(b + 2);
        off += get_f32s(b + off, o->q, 4);
        for (int i = 0; i < 3; i++) o->euler[i] = o->bias[i] = 0.0f;
        o->std[0] = o->std[1] = 0.0f;
        if (o->content & ORIENT_OUT_EULER) off += get_f32s(b + off, o->euler, 3);
        if (o->content & ORIENT_OUT_BIAS) off += get_f32s(b + off, o->bias, 3);
        if (o->content & ORIENT_OUT_STD) off += get_f32s(b + off, o->std, 2);
        break;
    }
    case ORIENT_MSG_SAMPLE: {
        orient_msg_sample *s = &m->u.sample;
        size_t off = 2;
        s->content = b[0];
        for (int i = 0; i < 3; i++) s->gyr[i] = s->acc[i] = s->mag[i] = 0.0f;
        if (s->content & ORIENT_SAMPLE_GYRO) off += get_f32s(b + off, s->gyr, 3);
        if (s->content & ORIENT_SAMPLE_ACC) off += get_f32s(b + off, s->acc, 3);
        if (s->content & ORIENT_SAMPLE_MAG) off += get_f32s(b + off, s->mag, 3);
        break;
    }
    case ORIENT_MSG_STATUS: {
        orient_msg_status *s = &m->u.status;
        s->uptime_ms = get_u32(b + 0);
        s->sample_rate_hz = get_f32(b + 4);
        s->output_rate_hz = get_f32(b + 8);
        s->samples = get_u32(b + 12);
        s->dropped_samples = get_u32(b + 16);
        s->missed_interrupts = get_u32(b + 20);
        s->tx_dropped_frames = get_u32(b + 24);
        s->cmd_crc_errors = get_u32(b + 28);
        s->cmd_rejected = get_u32(b + 32);
        s->bus_errors = get_u32(b + 36);
        s->est_flags = get_u16(b + 40);
        s->mode = b[42];
        s->streaming = b[43];
        s->fw_version[0] = b[44];
        s->fw_version[1] = b[45];
        s->fw_version[2] = b[46];
        break;
    }
    case ORIENT_MSG_COMMAND: {
        orient_msg_command *c = &m->u.command;
        c->cmd = b[0];
        c->nargs = (uint8_t)(n - 1);
        for (size_t i = 1; i < n; i++) c->args[i - 1] = b[i];
        break;
    }
    case ORIENT_MSG_REPLY: {
        orient_msg_reply *r = &m->u.reply;
        r->cmd = b[0];
        r->status = b[1];
        r->cmd_seq = get_u16(b + 2);
        r->ndata = (uint8_t)(n - 4);
        for (size_t i = 4; i < n; i++) r->data[i - 4] = b[i];
        break;
    }
    case ORIENT_MSG_TEXT: {
        orient_msg_text *t = &m->u.text;
        t->len = (uint8_t)n;
        for (size_t i = 0; i < n; i++) t->text[i] = (char)b[i];
        t->text[n] = '\0';
        break;
    }
    default:
        break;
    }
}

orient_frame_result orient_packet_parse(const uint8_t *pkt, size_t n, orient_message *m)
{
    const uint8_t *body = pkt + ORIENT_HEADER_LEN;
    size_t body_len;

    if (n < ORIENT_MIN_PACKET || n > ORIENT_MAX_PACKET) return ORIENT_FRAME_BAD_LENGTH;
    body_len = n - ORIENT_MIN_PACKET;
    if (get_u32(pkt + n - ORIENT_CRC_LEN) != orient_crc32(0, pkt, n - ORIENT_CRC_LEN)) return ORIENT_FRAME_BAD_CRC;
    if (pkt[0] != ORIENT_PROTOCOL_VERSION) return ORIENT_FRAME_BAD_VERSION;
    if (!type_known(pkt[1])) return ORIENT_FRAME_UNKNOWN_TYPE;
    if (!body_layout_ok(pkt[1], body, body_len)) return ORIENT_FRAME_BAD_LENGTH;
    m->h.version = pkt[0];
    m->h.type = pkt[1];
    m->h.seq = get_u16(pkt + 2);
    m->h.timestamp_us = get_u64(pkt + 4);
    body_decode(pkt[1], body, body_len, m);
    return ORIENT_FRAME_OK;
}

orient_frame_result orient_frame_parse(const uint8_t *enc, size_t n, orient_message *m)
{
    /* A frame of n bytes decodes to at most n - 1 bytes, so this buffer always suffices and COBS is checked over
     * the whole frame before the packet length is (checks 2 and 3 stay in order). */
    uint8_t pkt[ORIENT_MAX_ENCODED];
    size_t len;
    int rc;

    if (n > ORIENT_MAX_ENCODED) return ORIENT_FRAME_OVERSIZE;
    rc = orient_cobs_decode(enc, n, pkt, sizeof pkt, &len);
    if (rc != ORIENT_OK) return ORIENT_FRAME_BAD_COBS;
    return orient_packet_parse(pkt, len, m);
}

/* ------------------------------------------------------------------------------------------ stream decoder */
void orient_decoder_init(orient_decoder *d)
{
    d->len = 0;
    d->extra = 0;
    d->stats.ok = d->stats.bad_cobs = d->stats.bad_crc = d->stats.bad_version = 0;
    d->stats.unknown_type = d->stats.bad_length = d->stats.oversize = d->stats.garbage_bytes = 0;
}

orient_frame_result orient_decoder_push(orient_decoder *d, uint8_t byte, orient_message *msg)
{
    orient_frame_result r;
    size_t n;

    if (byte != 0) {
        if (d->len < sizeof d->buf) {
            d->buf[d->len++] = byte;
        } else if (d->extra < UINT32_MAX) {
            d->extra++; /* oversize: stop buffering, keep counting until the delimiter */
        }
        return ORIENT_FRAME_NONE;
    }
    if (d->len == 0) return ORIENT_FRAME_NONE; /* empty frame: a delimiter before a frame or repeated */
    n = d->len;
    r = d->extra ? ORIENT_FRAME_OVERSIZE : orient_frame_parse(d->buf, n, msg);
    switch (r) {
    case ORIENT_FRAME_OK: d->stats.ok++; break;
    case ORIENT_FRAME_OVERSIZE: d->stats.oversize++; break;
    case ORIENT_FRAME_BAD_COBS: d->stats.bad_cobs++; break;
    case ORIENT_FRAME_BAD_LENGTH: d->stats.bad_length++; break;
    case ORIENT_FRAME_BAD_CRC: d->stats.bad_crc++; break;
    case ORIENT_FRAME_BAD_VERSION: d->stats.bad_version++; break;
    case ORIENT_FRAME_UNKNOWN_TYPE: d->stats.unknown_type++; break;
    case ORIENT_FRAME_NONE: break;
    }
    if (r != ORIENT_FRAME_OK) d->stats.garbage_bytes += (uint32_t)n + d->extra;
    d->len = 0;
    d->extra = 0;
    return r;
}

size_t orient_decoder_feed(orient_decoder *d, const uint8_t *data, size_t n, orient_message *msg, bool *got)
{
    *got = false;
    for (size_t i = 0; i < n; i++) {
        if (orient_decoder_push(d, data[i], msg) == ORIENT_FRAME_OK) {
            *got = true;
            return i + 1;
        }
    }
    return n;
}
