/* SPDX-License-Identifier: MIT */
/*
 * fuzz_command.c - libFuzzer harness for the device's command parser (firmware/protocol/command.c).
 * The input is a stream of frames as a host would send them; each accepted COMMAND goes to orient_cmd_handle.
 * Properties (a violation aborts): no out-of-bounds access (ASan/UBSan); a command answered with any status
 * other than OK leaves the configuration unchanged ("a rejected command changes no state", command.h); a reply
 * always fits a REPLY body and re-encodes; the configuration stays valid (mode 0..2, rate positive and finite,
 * unit mounting quaternion). Calibration samples are fed from the input bytes too.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "orient/command.h"
#include "orient/frame.h"
#include "orient/error.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_cfg(const orient_device_config *c)
{
    float n;
    if (c->mode > 2) abort();
    if (!(isfinite(c->rate_hz) && c->rate_hz > 0.0f)) abort();
    n = sqrtf(c->mount_q[0] * c->mount_q[0] + c->mount_q[1] * c->mount_q[1] + c->mount_q[2] * c->mount_q[2] +
              c->mount_q[3] * c->mount_q[3]);
    if (!(fabsf(n - 1.0f) < 1e-3f)) abort();
}

static void check_reply(const orient_msg_reply *rep, uint16_t seq)
{
    orient_message m;
    uint8_t wire[ORIENT_MAX_FRAME];
    size_t len;
    if (rep->ndata > sizeof rep->data) abort();
    memset(&m, 0, sizeof m);
    m.h.version = ORIENT_PROTOCOL_VERSION;
    m.h.type = ORIENT_MSG_REPLY;
    m.h.seq = seq;
    m.u.reply = *rep;
    if (orient_frame_encode(&m, wire, sizeof wire, &len) != ORIENT_OK) abort();
}

static void handle(orient_cmd_state *st, const orient_message *msg, const orient_msg_status *status)
{
    orient_device_config before = st->cfg;
    orient_msg_reply rep;
    uint32_t act = 0;
    memset(&rep, 0, sizeof rep);
    if (orient_cmd_handle(st, msg, status, &rep, &act)) {
        if (rep.status != ORIENT_REPLY_OK && memcmp(&before, &st->cfg, sizeof before) != 0) abort();
        check_reply(&rep, msg->h.seq);
    }
    check_cfg(&st->cfg);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint8_t fw[3] = {0, 1, 0};
    static orient_cmd_state st;
    static orient_decoder dec;
    static orient_message msg;
    orient_msg_status status;
    size_t i;
    double t = 0.0;
    orient_cmd_init(&st, 200.0f, "fuzzimu", fw);
    orient_decoder_init(&dec);
    memset(&status, 0, sizeof status);
    check_cfg(&st.cfg);

    /* 1. The bytes as a raw COMMAND body (cmd, nargs, args...), so the parser gets deep inputs directly. */
    if (size >= 2) {
        memset(&msg, 0, sizeof msg);
        msg.h.version = ORIENT_PROTOCOL_VERSION;
        msg.h.type = ORIENT_MSG_COMMAND;
        msg.h.seq = 7;
        msg.u.command.cmd = data[0];
        msg.u.command.nargs = (uint8_t)(size - 1 > sizeof msg.u.command.args ? sizeof msg.u.command.args : size - 1);
        memcpy(msg.u.command.args, data + 1, msg.u.command.nargs);
        handle(&st, &msg, (data[0] & 1) ? &status : NULL);
    }

    /* 2. The bytes as a wire stream: every frame goes through the command path's accounting. */
    for (i = 0; i < size; i++) {
        orient_frame_result r = orient_decoder_push(&dec, data[i], &msg);
        if (r == ORIENT_FRAME_NONE) continue;
        if (orient_cmd_accept_frame(&st, r, &msg)) handle(&st, &msg, &status);
    }

    /* 3. If a calibration is running, feed it samples made from the input until it ends. */
    for (i = 0; st.calibrating && i < 5000; i++) {
        float g[3], a[3];
        orient_msg_reply rep;
        uint32_t act = 0;
        uint8_t b = size ? data[i % size] : 0;
        g[0] = (float)(b & 7) * 1e-3f, g[1] = 0.0f, g[2] = -1e-3f;
        a[0] = 0.0f, a[1] = 0.0f, a[2] = 9.81f + (float)(b >> 5) * 0.01f;
        t += 0.005;
        if (orient_cmd_cal_sample(&st, t, g, (b & 8) ? NULL : a, &rep, &act)) check_reply(&rep, st.cal_cmd_seq);
        check_cfg(&st.cfg);
    }
    if (st.calibrating) {
        orient_msg_reply rep;
        (void)orient_cmd_cal_abort(&st, &rep);
    }
    return 0;
}
