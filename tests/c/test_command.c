/* SPDX-License-Identifier: MIT */
/*
 * test_command.c - the device-side command parser (firmware/protocol/command.c): every command of the table in
 * docs/PROTOCOL.md, malformed and unknown commands answered with an error reply, gyro calibration, and random
 * commands / random bytes on the command path (no crash, no hang, state unchanged by every rejected command).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "orient/command.h"
#include "orient/frame.h"


static uint32_t rng_state = 0x9E3779B9u;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

static const uint8_t FW[3] = {0, 1, 0};

/* Field-by-field, bit-exact comparison of two configurations (no padding bytes involved). */
static int cfg_equal(const orient_device_config *a, const orient_device_config *b)
{
    return a->streaming == b->streaming && a->mode == b->mode && a->content == b->content &&
           a->samples == b->samples && a->status_period_ms == b->status_period_ms &&
           memcmp(&a->rate_hz, &b->rate_hz, sizeof a->rate_hz) == 0 &&
           memcmp(&a->sensor_rate_hz, &b->sensor_rate_hz, sizeof a->sensor_rate_hz) == 0 &&
           memcmp(a->mount_q, b->mount_q, sizeof a->mount_q) == 0 &&
           memcmp(a->calib[0].offset, b->calib[0].offset, sizeof a->calib[0].offset) == 0 &&
           memcmp(a->calib[0].matrix, b->calib[0].matrix, sizeof a->calib[0].matrix) == 0 &&
           memcmp(a->calib[1].offset, b->calib[1].offset, sizeof a->calib[1].offset) == 0 &&
           memcmp(a->calib[1].matrix, b->calib[1].matrix, sizeof a->calib[1].matrix) == 0 &&
           memcmp(a->calib[2].offset, b->calib[2].offset, sizeof a->calib[2].offset) == 0 &&
           memcmp(a->calib[2].matrix, b->calib[2].matrix, sizeof a->calib[2].matrix) == 0;
}

static orient_message mk(uint16_t seq, uint8_t cmd, const void *args, size_t n)
{
    orient_message m;
    memset(&m, 0, sizeof m);
    m.h.version = ORIENT_PROTOCOL_VERSION;
    m.h.type = ORIENT_MSG_COMMAND;
    m.h.seq = seq;
    m.u.command.cmd = cmd;
    m.u.command.nargs = (uint8_t)n;
    if (n) memcpy(m.u.command.args, args, n);
    return m;
}

static void put_f(uint8_t *p, float v)
{
    memcpy(p, &v, 4); /* the test machine is little-endian, like the wire (checked in main) */
}

static float get_f(const uint8_t *p)
{
    float v;
    memcpy(&v, p, 4);
    return v;
}

typedef struct {
    orient_msg_reply r;
    uint32_t act;
    bool now;
} result;

static result run(orient_cmd_state *st, const orient_message *m, const orient_msg_status *status)
{
    result res;
    memset(&res, 0, sizeof res);
    res.now = orient_cmd_handle(st, m, status, &res.r, &res.act);
    return res;
}

/* A command that must be rejected with want_status and must change nothing. */
static void expect_reject(orient_cmd_state *st, const char *what, uint8_t cmd, const void *args, size_t n,
                          uint8_t want_status)
{
    orient_device_config before = st->cfg;
    uint32_t rej = st->rejected;
    orient_message m = mk(77, cmd, args, n);
    result r = run(st, &m, NULL);
    CHECK_MSG(r.now && r.r.status == want_status, "%s: status %u want %u", what, r.r.status, want_status);
    CHECK_MSG(r.r.cmd == cmd && r.r.cmd_seq == 77 && r.r.ndata == 0, "%s: reply header", what);
    CHECK_MSG(r.act == 0, "%s: actions 0x%x on a rejected command", what, (unsigned)r.act);
    CHECK_MSG(cfg_equal(&before, &st->cfg), "%s: a rejected command changed the configuration", what);
    CHECK_MSG(st->rejected == rej + (want_status == ORIENT_REPLY_BAD_ARGUMENT ||
                                 want_status == ORIENT_REPLY_UNKNOWN_COMMAND),
          "%s: cmd_rejected not counted", what);
    CHECK_MSG(!st->calibrating, "%s: calibration started", what);
}

static void test_each_command(void)
{
    orient_cmd_state st;
    uint8_t a[64];
    result r;
    orient_message m;

    orient_cmd_init(&st, 1000.0f, "mpu9250", FW);
    CHECK_MSG(!st.cfg.streaming && st.cfg.mode == 1 && st.cfg.content == 0 && !st.cfg.samples &&
              st.cfg.status_period_ms == 1000 && st.cfg.mount_q[0] == 1.0f && st.cfg.calib[1].matrix[4] == 1.0f,
          "defaults");

    /* START / STOP */
    m = mk(1, ORIENT_CMD_START, NULL, 0);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.now && r.r.status == 0 && r.r.cmd == 1 && r.r.cmd_seq == 1 && st.cfg.streaming &&
              r.act == ORIENT_ACT_STREAMING,
          "START");
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && st.cfg.streaming && r.act == 0, "START twice is OK and idempotent");
    m = mk(2, ORIENT_CMD_STOP, NULL, 0);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && !st.cfg.streaming && r.act == ORIENT_ACT_STREAMING, "STOP");
    expect_reject(&st, "START with args", ORIENT_CMD_START, "x", 1, ORIENT_REPLY_BAD_ARGUMENT);
    expect_reject(&st, "STOP with args", ORIENT_CMD_STOP, "xy", 2, ORIENT_REPLY_BAD_ARGUMENT);

    /* SET_RATE: effective rate is the sensor rate over an integer decimation. */
    put_f(a, 300.0f);
    m = mk(3, ORIENT_CMD_SET_RATE, a, 4);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && r.r.ndata == 4 && fabsf(get_f(r.r.data) - 1000.0f / 3.0f) < 1e-3f &&
              fabsf(st.cfg.rate_hz - 1000.0f / 3.0f) < 1e-3f && (r.act & ORIENT_ACT_RATE),
          "SET_RATE 300 -> 333.3 (got %g)", (double)get_f(r.r.data));
    put_f(a, 1000.0f);
    m = mk(4, ORIENT_CMD_SET_RATE, a, 4);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && st.cfg.rate_hz == 1000.0f, "SET_RATE at the sensor rate");
    {
        const float bad[] = {0.0f, -1.0f, 1000.5f, NAN, INFINITY, -INFINITY, 1e30f};
        for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            put_f(a, bad[i]);
            expect_reject(&st, "SET_RATE out of range", ORIENT_CMD_SET_RATE, a, 4, ORIENT_REPLY_BAD_ARGUMENT);
        }
        expect_reject(&st, "SET_RATE short", ORIENT_CMD_SET_RATE, a, 3, ORIENT_REPLY_BAD_ARGUMENT);
        expect_reject(&st, "SET_RATE long", ORIENT_CMD_SET_RATE, a, 5, ORIENT_REPLY_BAD_ARGUMENT);
    }
    CHECK_MSG(orient_cmd_decimation(1000.0f, 1e-9f) == 1000000u && orient_cmd_decimation(1000.0f, 2000.0f) == 1 &&
              orient_cmd_decimation(0.0f, 5.0f) == 1 && orient_cmd_decimation(1000.0f, 100.0f) == 10,
          "decimation bounds");

    /* SET_CONTENT */
    a[0] = 7;
    a[1] = 1;
    a[2] = 0xF4;
    a[3] = 0x01; /* 500 ms */
    m = mk(5, ORIENT_CMD_SET_CONTENT, a, 4);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && st.cfg.content == 7 && st.cfg.samples && st.cfg.status_period_ms == 500 &&
              r.act == ORIENT_ACT_CONTENT,
          "SET_CONTENT");
    a[0] = 8;
    expect_reject(&st, "SET_CONTENT reserved bit", ORIENT_CMD_SET_CONTENT, a, 4, ORIENT_REPLY_BAD_ARGUMENT);
    a[0] = 1;
    a[1] = 2;
    expect_reject(&st, "SET_CONTENT samples=2", ORIENT_CMD_SET_CONTENT, a, 4, ORIENT_REPLY_BAD_ARGUMENT);
    expect_reject(&st, "SET_CONTENT short", ORIENT_CMD_SET_CONTENT, a, 2, ORIENT_REPLY_BAD_ARGUMENT);

    /* RESET_ORIENTATION / ZERO_HEADING: actions only. */
    m = mk(6, ORIENT_CMD_RESET_ORIENTATION, NULL, 0);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && r.act == ORIENT_ACT_RESET_ORIENTATION, "RESET_ORIENTATION");
    m = mk(7, ORIENT_CMD_ZERO_HEADING, NULL, 0);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && r.act == ORIENT_ACT_ZERO_HEADING, "ZERO_HEADING");
    expect_reject(&st, "RESET_ORIENTATION with args", ORIENT_CMD_RESET_ORIENTATION, a, 1,
                  ORIENT_REPLY_BAD_ARGUMENT);
    expect_reject(&st, "ZERO_HEADING with args", ORIENT_CMD_ZERO_HEADING, a, 4, ORIENT_REPLY_BAD_ARGUMENT);

    /* SET_MOUNTING: unit within 1e-3, stored normalized. */
    {
        const float q[4] = {0.70710677f, 0.0f, 0.0f, 0.70760677f}; /* norm 1.00035 */
        for (int i = 0; i < 4; i++) put_f(a + 4 * i, q[i]);
        m = mk(8, ORIENT_CMD_SET_MOUNTING, a, 16);
        r = run(&st, &m, NULL);
        {
            double n = 0;
            for (int i = 0; i < 4; i++) n += (double)st.cfg.mount_q[i] * (double)st.cfg.mount_q[i];
            CHECK_MSG(r.r.status == 0 && r.act == ORIENT_ACT_MOUNTING && fabs(n - 1.0) < 1e-6 &&
                      st.cfg.mount_q[3] > 0.7f,
                  "SET_MOUNTING");
        }
        put_f(a, 0.9f);
        expect_reject(&st, "SET_MOUNTING non-unit", ORIENT_CMD_SET_MOUNTING, a, 16, ORIENT_REPLY_BAD_ARGUMENT);
        put_f(a, NAN);
        expect_reject(&st, "SET_MOUNTING NaN", ORIENT_CMD_SET_MOUNTING, a, 16, ORIENT_REPLY_BAD_ARGUMENT);
        for (int i = 0; i < 4; i++) put_f(a + 4 * i, 0.0f);
        expect_reject(&st, "SET_MOUNTING zero", ORIENT_CMD_SET_MOUNTING, a, 16, ORIENT_REPLY_BAD_ARGUMENT);
        expect_reject(&st, "SET_MOUNTING short", ORIENT_CMD_SET_MOUNTING, a, 12, ORIENT_REPLY_BAD_ARGUMENT);
    }

    /* SET_CALIBRATION */
    {
        const float off[3] = {0.1f, -0.2f, 0.3f};
        const float mat[9] = {1.01f, 0.002f, 0, 0, 0.99f, 0, 0, 0, 1.0f};
        a[0] = ORIENT_SENSOR_ACC;
        for (int i = 0; i < 3; i++) put_f(a + 1 + 4 * i, off[i]);
        for (int i = 0; i < 9; i++) put_f(a + 13 + 4 * i, mat[i]);
        m = mk(9, ORIENT_CMD_SET_CALIBRATION, a, 49);
        r = run(&st, &m, NULL);
        CHECK_MSG(r.r.status == 0 && r.act == ORIENT_ACT_CALIBRATION &&
                  memcmp(st.cfg.calib[1].offset, off, sizeof off) == 0 &&
                  memcmp(st.cfg.calib[1].matrix, mat, sizeof mat) == 0 && st.cfg.calib[0].offset[0] == 0.0f,
              "SET_CALIBRATION acc");
        a[0] = 3;
        expect_reject(&st, "SET_CALIBRATION sensor 3", ORIENT_CMD_SET_CALIBRATION, a, 49,
                      ORIENT_REPLY_BAD_ARGUMENT);
        a[0] = ORIENT_SENSOR_MAG;
        put_f(a + 13 + 4 * 8, 0.0f); /* third row zero: singular */
        put_f(a + 13 + 4 * 2, 0.0f);
        expect_reject(&st, "SET_CALIBRATION singular", ORIENT_CMD_SET_CALIBRATION, a, 49,
                      ORIENT_REPLY_BAD_ARGUMENT);
        put_f(a + 13 + 4 * 8, 1.0f);
        put_f(a + 1, INFINITY);
        expect_reject(&st, "SET_CALIBRATION inf offset", ORIENT_CMD_SET_CALIBRATION, a, 49,
                      ORIENT_REPLY_BAD_ARGUMENT);
        expect_reject(&st, "SET_CALIBRATION short", ORIENT_CMD_SET_CALIBRATION, a, 48, ORIENT_REPLY_BAD_ARGUMENT);
    }

    /* GET_VERSION */
    m = mk(10, ORIENT_CMD_GET_VERSION, NULL, 0);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && r.r.ndata == 20 && r.r.data[0] == ORIENT_PROTOCOL_VERSION && r.r.data[1] == 0 &&
              r.r.data[2] == 1 && memcmp(r.r.data + 4, "mpu9250\0\0\0\0\0\0\0\0\0", 16) == 0,
          "GET_VERSION");
    expect_reject(&st, "GET_VERSION with args", ORIENT_CMD_GET_VERSION, a, 1, ORIENT_REPLY_BAD_ARGUMENT);

    /* SET_MODE + GET_CONFIG */
    a[0] = 2;
    m = mk(11, ORIENT_CMD_SET_MODE, a, 1);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && st.cfg.mode == 2 && r.act == ORIENT_ACT_MODE, "SET_MODE 9d");
    a[0] = 3;
    expect_reject(&st, "SET_MODE 3", ORIENT_CMD_SET_MODE, a, 1, ORIENT_REPLY_BAD_ARGUMENT);
    expect_reject(&st, "SET_MODE no arg", ORIENT_CMD_SET_MODE, a, 0, ORIENT_REPLY_BAD_ARGUMENT);
    m = mk(12, ORIENT_CMD_GET_CONFIG, NULL, 0);
    r = run(&st, &m, NULL);
    CHECK_MSG(r.r.status == 0 && r.r.ndata == 28 && r.r.data[0] == 2 && r.r.data[1] == 7 && r.r.data[2] == 1 &&
              r.r.data[3] == 0 && get_f(r.r.data + 4) == 1000.0f && get_f(r.r.data + 8) == 1000.0f &&
              get_f(r.r.data + 12) == st.cfg.mount_q[0] && get_f(r.r.data + 24) == st.cfg.mount_q[3],
          "GET_CONFIG");

    /* GET_STATUS: the STATUS body, byte for byte as the encoder writes it. */
    {
        orient_msg_status s;
        orient_message sm;
        uint8_t body[ORIENT_MAX_BODY];
        size_t len;
        memset(&s, 0, sizeof s);
        s.uptime_ms = 123456;
        s.samples = 99;
        s.est_flags = 3;
        s.mode = 2;
        s.fw_version[1] = 1;
        m = mk(13, ORIENT_CMD_GET_STATUS, NULL, 0);
        r = run(&st, &m, &s);
        sm.h.type = ORIENT_MSG_STATUS;
        sm.u.status = s;
        CHECK_MSG(orient_body_encode(&sm, body, &len) == 0, "status encode");
        CHECK_MSG(r.r.status == 0 && r.r.ndata == 48 && memcmp(r.r.data, body, 48) == 0, "GET_STATUS");
        r = run(&st, &m, NULL);
        CHECK_MSG(r.r.status == ORIENT_REPLY_FAILED && r.r.ndata == 0, "GET_STATUS without status FAILS");
    }

    /* Unknown commands. */
    {
        const uint8_t unknown[] = {0x00, 0x0E, 0x0F, 0x10, 0x7F, 0x80, 0xFF};
        for (size_t i = 0; i < sizeof unknown; i++) {
            expect_reject(&st, "unknown command", unknown[i], a, i, ORIENT_REPLY_UNKNOWN_COMMAND);
        }
    }
}

static void test_calibration(void)
{
    orient_cmd_state st;
    uint8_t a[4];
    orient_msg_reply rep;
    uint32_t act;
    result r;
    orient_message m;
    int done_at = -1;

    orient_cmd_init(&st, 200.0f, "lsm6dso", FW);
    put_f(a, 0.05f);
    expect_reject(&st, "CALIBRATE_GYRO 0.05 s", ORIENT_CMD_CALIBRATE_GYRO, a, 4, ORIENT_REPLY_BAD_ARGUMENT);
    put_f(a, 60.5f);
    expect_reject(&st, "CALIBRATE_GYRO 60.5 s", ORIENT_CMD_CALIBRATE_GYRO, a, 4, ORIENT_REPLY_BAD_ARGUMENT);
    put_f(a, NAN);
    expect_reject(&st, "CALIBRATE_GYRO NaN", ORIENT_CMD_CALIBRATE_GYRO, a, 4, ORIENT_REPLY_BAD_ARGUMENT);

    /* At rest with a bias: the reply carries the mean rate and the gyro offset becomes it. */
    put_f(a, 1.0f);
    m = mk(500, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
    r = run(&st, &m, NULL);
    CHECK_MSG(!r.now && st.calibrating, "CALIBRATE_GYRO starts without an immediate reply");
    {
        /* While calibrating: state-changing commands are BUSY, queries answer. */
        orient_device_config before = st.cfg;
        orient_message q = mk(501, ORIENT_CMD_START, NULL, 0);
        result b = run(&st, &q, NULL);
        CHECK_MSG(b.now && b.r.status == ORIENT_REPLY_BUSY && cfg_equal(&before, &st.cfg) && b.act == 0,
              "BUSY during calibration");
        q = mk(502, ORIENT_CMD_GET_CONFIG, NULL, 0);
        b = run(&st, &q, NULL);
        CHECK_MSG(b.r.status == ORIENT_REPLY_OK, "GET_CONFIG during calibration");
        q = mk(503, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
        b = run(&st, &q, NULL);
        CHECK_MSG(b.now && b.r.status == ORIENT_REPLY_BUSY, "second CALIBRATE_GYRO is BUSY");
    }
    for (int i = 0; i < 400; i++) {
        const float noise = (float)((int)(rnd() % 2001) - 1000) * 1e-6f; /* +-1 mrad/s */
        const float g[3] = {0.01f + noise, -0.02f - noise, 0.005f};
        const float acc[3] = {0.0f, 0.0f, 9.81f + noise};
        if (orient_cmd_cal_sample(&st, 10.0 + i * 0.005, g, acc, &rep, &act)) {
            done_at = i;
            break;
        }
    }
    CHECK_MSG(done_at == 200, "calibration of 1 s at 200 Hz ended at sample %d", done_at);
    CHECK_MSG(rep.cmd == ORIENT_CMD_CALIBRATE_GYRO && rep.cmd_seq == 500 && rep.status == ORIENT_REPLY_OK &&
              rep.ndata == 12 && act == ORIENT_ACT_CALIBRATION,
          "calibration reply");
    CHECK_MSG(fabsf(get_f(rep.data) - 0.01f) < 2e-4f && fabsf(get_f(rep.data + 4) + 0.02f) < 2e-4f &&
              fabsf(get_f(rep.data + 8) - 0.005f) < 1e-6f,
          "bias %g %g %g", (double)get_f(rep.data), (double)get_f(rep.data + 4), (double)get_f(rep.data + 8));
    CHECK_MSG(fabsf(st.cfg.calib[0].offset[0] - 0.01f) < 2e-4f && !st.calibrating, "gyro offset set");

    /* Moving: FAILED, offset unchanged. */
    {
        float before = st.cfg.calib[0].offset[0];
        bool done = false;
        m = mk(600, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
        (void)run(&st, &m, NULL);
        for (int i = 0; i < 400 && !done; i++) {
            const float g[3] = {0.5f * sinf((float)i * 0.1f), 0.0f, 0.0f};
            done = orient_cmd_cal_sample(&st, 20.0 + i * 0.005, g, NULL, &rep, &act);
        }
        CHECK_MSG(done && rep.status == ORIENT_REPLY_FAILED && rep.cmd_seq == 600 && rep.ndata == 0 && act == 0 &&
                  st.cfg.calib[0].offset[0] == before,
              "calibration while moving fails and changes nothing");
    }
    /* A slow steady rotation has no rate variance: it must not be taken for a bias (it once was: 5 deg/s about x
     * tilts gravity by 5 deg over the window, an accelerometer std of only 0.25 m/s^2). */
    {
        const float w = 5.0f * 0.017453293f;
        bool done = false;
        float before = st.cfg.calib[0].offset[0];
        m = mk(610, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
        (void)run(&st, &m, NULL);
        for (int i = 0; i < 400 && !done; i++) {
            const float th = w * (float)i * 0.005f;
            const float g[3] = {w, 0.0f, 0.0f};
            const float acc[3] = {0.0f, 9.81f * sinf(th), 9.81f * cosf(th)};
            done = orient_cmd_cal_sample(&st, 30.0 + i * 0.005, g, acc, &rep, &act);
        }
        CHECK_MSG(done && rep.status == ORIENT_REPLY_FAILED && rep.cmd_seq == 610 && act == 0 &&
                  st.cfg.calib[0].offset[0] == before,
              "slow tilting rotation fails (status %d)", rep.status);
        /* A turn about the vertical (10 deg/s): only the magnetometer sees it. */
        done = false;
        m = mk(611, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
        (void)run(&st, &m, NULL);
        for (int i = 0; i < 400 && !done; i++) {
            const float th = 2.0f * w * (float)i * 0.005f;
            const float g[3] = {0.0f, 0.0f, 2.0f * w};
            const float acc[3] = {0.0f, 0.0f, 9.81f};
            const float mag[3] = {20.0f * sinf(th), 20.0f * cosf(th), -45.0f};
            done = orient_cmd_cal_sample_mag(&st, 40.0 + i * 0.005, g, acc, i % 2 ? mag : NULL, &rep, &act);
        }
        CHECK_MSG(done && rep.status == ORIENT_REPLY_FAILED && rep.cmd_seq == 611, "slow turn about the vertical fails");
        /* At rest with realistic noise (acc +-0.05 m/s^2, field +-0.5 uT): OK, with the field checked too. */
        done = false;
        m = mk(612, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
        (void)run(&st, &m, NULL);
        for (int i = 0; i < 400 && !done; i++) {
            const float n1 = (float)((int)(rnd() % 2001) - 1000) * 1e-3f, n2 = (float)((int)(rnd() % 2001) - 1000) * 1e-3f;
            const float g[3] = {0.01f + 0.002f * n1, -0.02f, 0.005f + 0.002f * n2};
            const float acc[3] = {0.05f * n1, 0.05f * n2, 9.81f + 0.05f * n1 * n2};
            const float mag[3] = {0.5f * n2, 20.0f + 0.5f * n1, -45.0f};
            done = orient_cmd_cal_sample_mag(&st, 50.0 + i * 0.005, g, acc, i % 2 ? mag : NULL, &rep, &act);
        }
        CHECK_MSG(done && rep.status == ORIENT_REPLY_OK && rep.cmd_seq == 612, "noisy rest passes (status %d)", rep.status);
    }
    /* Non-finite samples are skipped; too few samples fail; abort replies FAILED. */
    {
        const float bad[3] = {NAN, 0, 0};
        const float g[3] = {0, 0, 0};
        m = mk(700, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
        (void)run(&st, &m, NULL);
        CHECK_MSG(!orient_cmd_cal_sample(&st, 1.0, bad, NULL, &rep, &act) && st.cal_n == 0, "NaN sample skipped");
        CHECK_MSG(!orient_cmd_cal_sample(&st, 1.0, g, NULL, &rep, &act), "first sample");
        for (int k = 0; k < 8; k++) {
            CHECK_MSG(!orient_cmd_cal_sample(&st, 2.5 + k, g, NULL, &rep, &act), "ended before 10 samples (%d)", k);
        }
        CHECK_MSG(orient_cmd_cal_sample(&st, 11.0, g, NULL, &rep, &act) && rep.status == ORIENT_REPLY_OK &&
                  rep.cmd_seq == 700,
              "a window at a low rate ends at the 10th sample");
        m = mk(701, ORIENT_CMD_CALIBRATE_GYRO, a, 4);
        (void)run(&st, &m, NULL);
        CHECK_MSG(orient_cmd_cal_abort(&st, &rep) && rep.status == ORIENT_REPLY_FAILED && rep.cmd_seq == 701 &&
                  !st.calibrating,
              "abort");
        CHECK_MSG(!orient_cmd_cal_abort(&st, &rep), "abort when idle");
        CHECK_MSG(!orient_cmd_cal_sample(&st, 3.0, g, NULL, &rep, &act), "sample when idle");
    }
}

static void test_frame_accounting(void)
{
    orient_cmd_state st;
    orient_message m;
    orient_cmd_init(&st, 100.0f, NULL, NULL);
    memset(&m, 0, sizeof m);
    m.h.type = ORIENT_MSG_COMMAND;
    CHECK_MSG(orient_cmd_accept_frame(&st, ORIENT_FRAME_OK, &m), "COMMAND accepted");
    CHECK_MSG(!orient_cmd_accept_frame(&st, ORIENT_FRAME_NONE, &m) && st.crc_errors == 0 && st.rejected == 0,
          "no frame");
    CHECK_MSG(!orient_cmd_accept_frame(&st, ORIENT_FRAME_BAD_CRC, &m) && st.crc_errors == 1, "bad crc");
    CHECK_MSG(!orient_cmd_accept_frame(&st, ORIENT_FRAME_BAD_COBS, &m) && st.crc_errors == 2, "bad cobs");
    CHECK_MSG(!orient_cmd_accept_frame(&st, ORIENT_FRAME_BAD_VERSION, &m) && st.rejected == 1, "bad version");
    CHECK_MSG(!orient_cmd_accept_frame(&st, ORIENT_FRAME_OVERSIZE, &m) && st.rejected == 2, "oversize");
    m.h.type = ORIENT_MSG_ORIENTATION;
    CHECK_MSG(!orient_cmd_accept_frame(&st, ORIENT_FRAME_OK, &m) && st.rejected == 3, "non-command message");
    {
        /* Handling a non-COMMAND message directly is answered, never acted on. */
        orient_device_config before = st.cfg;
        result r = run(&st, &m, NULL);
        CHECK_MSG(r.now && r.r.status == ORIENT_REPLY_UNKNOWN_COMMAND && cfg_equal(&before, &st.cfg), "non-command");
    }
}

/* Random commands: random id (mostly valid ones), random length (often the right one), random argument bytes
 * that are often near-valid. Every reply must be well formed and every non-OK reply must leave the state alone. */
static void test_random_commands(void)
{
    static const uint8_t right_len[14] = {0, 0, 0, 4, 4, 0, 0, 4, 16, 49, 0, 0, 1, 0};
    orient_cmd_state st;
    orient_msg_status status;
    int nok = 0, nbad = 0, nunknown = 0, nbusy = 0, ncal = 0;
    memset(&status, 0, sizeof status);
    orient_cmd_init(&st, 400.0f, "icm42688", FW);
    for (int it = 0; it < 300000; it++) {
        uint8_t args[ORIENT_MAX_BODY];
        uint8_t cmd = (uint8_t)(rnd() % 8 == 0 ? rnd() : 1 + rnd() % 13);
        size_t n = (rnd() % 4 == 0 || cmd > 13 || cmd == 0) ? rnd() % 60 : right_len[cmd];
        orient_device_config before = st.cfg;
        bool was_cal = st.calibrating;
        orient_message m;
        result r;
        for (size_t i = 0; i < n; i++) {
            switch (rnd() % 4) {
            case 0: args[i] = (uint8_t)rnd(); break;
            case 1: args[i] = (uint8_t)(rnd() % 3); break;
            case 2: args[i] = 0x3F; break; /* exponent bytes of floats near 1 */
            default: args[i] = 0x80; break;
            }
        }
        if (cmd == ORIENT_CMD_CALIBRATE_GYRO && rnd() % 2) {
            float sec = 0.1f;
            memcpy(args, &sec, 4);
        }
        m = mk((uint16_t)it, cmd, args, n);
        r = run(&st, &m, &status);
        if (!r.now) {
            CHECK_MSG(cmd == ORIENT_CMD_CALIBRATE_GYRO && st.calibrating && !was_cal, "only CALIBRATE_GYRO defers");
            ncal++;
            /* Finish it with a few samples so that the fuzz keeps reaching the other commands. */
            for (int k = 0; k < 30; k++) {
                const float g[3] = {0, 0, 0};
                orient_msg_reply rep;
                uint32_t act;
                if (orient_cmd_cal_sample(&st, 3.0 * k, g, g, &rep, &act)) { /* 3 s apart: any window <= 60 s ends */
                    CHECK_MSG(rep.cmd_seq == (uint16_t)it && rep.status == ORIENT_REPLY_OK, "cal reply");
                    break;
                }
            }
            CHECK_MSG(!st.calibrating, "calibration did not end");
            continue;
        }
        CHECK_MSG(r.r.cmd == cmd && r.r.cmd_seq == (uint16_t)it, "reply names the command");
        switch (r.r.status) {
        case ORIENT_REPLY_OK: nok++; break;
        case ORIENT_REPLY_BAD_ARGUMENT: nbad++; break;
        case ORIENT_REPLY_UNKNOWN_COMMAND: nunknown++; break;
        case ORIENT_REPLY_BUSY: nbusy++; break;
        default: break;
        }
        if (r.r.status != ORIENT_REPLY_OK) {
            CHECK_MSG(cfg_equal(&before, &st.cfg) && r.act == 0 && r.r.ndata == 0, "rejected command %u changed state",
                  cmd);
        }
        {
            /* Every reply encodes into a valid frame. */
            orient_message rm;
            uint8_t fr[ORIENT_MAX_FRAME];
            size_t len;
            rm.h.version = ORIENT_PROTOCOL_VERSION;
            rm.h.type = ORIENT_MSG_REPLY;
            rm.h.seq = 1;
            rm.h.timestamp_us = 2;
            rm.u.reply = r.r;
            CHECK_MSG(orient_frame_encode(&rm, fr, sizeof fr, &len) == 0, "reply does not encode");
        }
        /* The configuration always stays valid. */
        CHECK_MSG(st.cfg.mode <= 2 && (st.cfg.content & ~7u) == 0 && st.cfg.rate_hz > 0.0f &&
                  st.cfg.rate_hz <= st.cfg.sensor_rate_hz,
              "configuration became invalid");
    }
    CHECK_MSG(nok > 1000 && nbad > 1000 && nunknown > 1000 && ncal > 10, "fuzz coverage: ok %d bad %d unknown %d cal %d",
          nok, nbad, nunknown, ncal);
    (void)nbusy;
}

/* Random bytes through the stream decoder into the command path: no crash, and state changes only when a frame
 * really was a valid COMMAND. */
static void test_random_bytes(void)
{
    orient_cmd_state st;
    orient_decoder d;
    orient_message m;
    uint32_t handled = 0;
    orient_cmd_init(&st, 100.0f, "sim", FW);
    orient_decoder_init(&d);
    for (int i = 0; i < 2000000; i++) {
        uint32_t r = rnd();
        uint8_t b = (uint8_t)(r % 24 == 0 ? 0 : (r >> 8));
        orient_frame_result fr = orient_decoder_push(&d, b, &m);
        if (orient_cmd_accept_frame(&st, fr, &m)) {
            orient_msg_reply rep;
            uint32_t act;
            (void)orient_cmd_handle(&st, &m, NULL, &rep, &act);
            handled++;
        }
    }
    CHECK_MSG(st.crc_errors + st.rejected + handled ==
              d.stats.ok + d.stats.bad_cobs + d.stats.bad_crc + d.stats.bad_version + d.stats.unknown_type +
                  d.stats.bad_length + d.stats.oversize,
          "every frame accounted");
    CHECK_MSG(st.crc_errors > 1000, "random bytes gave %u CRC/COBS errors", (unsigned)st.crc_errors);
    CHECK_MSG(handled == 0 && !st.cfg.streaming && st.cfg.mode == 1, "random bytes were taken for a command");
}

/* Host encodes COMMAND -> bytes -> device decoder -> handler -> REPLY frame -> host decoder. */
static void test_end_to_end(void)
{
    orient_cmd_state st;
    orient_decoder dev, host;
    orient_message cmd, got, reply_msg;
    uint8_t fr[ORIENT_MAX_FRAME], a[4];
    size_t len;
    bool have = false;
    orient_cmd_init(&st, 1000.0f, "sim", FW);
    orient_decoder_init(&dev);
    orient_decoder_init(&host);
    put_f(a, 100.0f);
    cmd = mk(4242, ORIENT_CMD_SET_RATE, a, 4);
    CHECK_MSG(orient_frame_encode(&cmd, fr, sizeof fr, &len) == 0, "encode command");
    for (size_t i = 0; i < len; i++) {
        if (orient_cmd_accept_frame(&st, orient_decoder_push(&dev, fr[i], &got), &got)) have = true;
    }
    CHECK_MSG(have, "device did not receive the command");
    if (!have) return;
    {
        orient_msg_reply rep;
        uint32_t act;
        CHECK_MSG(orient_cmd_handle(&st, &got, NULL, &rep, &act), "reply");
        reply_msg.h.version = ORIENT_PROTOCOL_VERSION;
        reply_msg.h.type = ORIENT_MSG_REPLY;
        reply_msg.h.seq = 9;
        reply_msg.h.timestamp_us = 1000;
        reply_msg.u.reply = rep;
    }
    CHECK_MSG(orient_frame_encode(&reply_msg, fr, sizeof fr, &len) == 0, "encode reply");
    have = false;
    for (size_t i = 0; i < len; i++) {
        if (orient_decoder_push(&host, fr[i], &got) == ORIENT_FRAME_OK) have = true;
    }
    CHECK_MSG(have && got.h.type == ORIENT_MSG_REPLY && got.u.reply.cmd_seq == 4242 && got.u.reply.status == 0 &&
              got.u.reply.ndata == 4 && get_f(got.u.reply.data) == 100.0f,
          "reply round trip");
}


/* The shared limits (tests/vectors/protocol/command_limits.txt): content names, SET_RATE's range and the
 * calibration check, each case through the check function and through the command itself. Issue 12 item 5:
 * `calibration acc 1e38 0 0 1e38 0 0 0 1e38 0 0 0 1e38` (its float determinant overflows) and `rate 1e-30` were
 * accepted. */
static void test_limits_vectors(void)
{
    const char *path = ORIENT_SOURCE_DIR "/tests/vectors/protocol/command_limits.txt";
    char line[512];
    long lineno = 0;
    int ncontent = 0, nrate = 0, ncalib = 0;
    FILE *fp = fopen(path, "r");
    CHECK_MSG(fp != NULL, "open %s", path);
    if (!fp) return;
    while (fgets(line, sizeof line, fp)) {
        char kind[16], a1[64], a2[64];
        int off = 0;
        lineno++;
        if (line[0] == '#' || line[0] == '\n') continue;
        if (sscanf(line, "%15s %63s %63s %n", kind, a1, a2, &off) < 3) {
            CHECK_MSG(0, "%s:%ld: malformed line", path, lineno);
            continue;
        }
        if (!strcmp(kind, "content")) {
            uint8_t bits = 0xEE;
            int want = atoi(a2), rc = orient_cmd_content_parse(a1, &bits);
            CHECK_MSG(want < 0 ? (rc == -1 && bits == 0xEE) : (rc == 0 && bits == (uint8_t)want),
                      "%s:%ld: content '%s': rc %d bits %u, want %d", path, lineno, a1, rc, bits, want);
            ncontent++;
        } else if (!strcmp(kind, "rate")) {
            float sensor = strtof(a2, NULL), hz;
            char hzs[64];
            bool ok = !strcmp(a1, "ok");
            orient_cmd_state st;
            uint8_t arg[4];
            if (sscanf(line + off, "%63s", hzs) != 1) {
                CHECK_MSG(0, "%s:%ld: rate without HZ", path, lineno);
                continue;
            }
            errno = 0;
            hz = strtof(hzs, NULL); /* 1e39 does not fit a float32: inf, as the wire would carry it */
            CHECK_MSG((orient_cmd_rate_problem(sensor, hz) == NULL) == ok, "%s:%ld: rate %s on %g Hz: want %s", path,
                      lineno, hzs, (double)sensor, a1);
            orient_cmd_init(&st, sensor, "sim", FW);
            put_f(arg, hz);
            if (ok) {
                orient_message m = mk(5, ORIENT_CMD_SET_RATE, arg, 4);
                result r = run(&st, &m, NULL);
                float eff = get_f(r.r.data);
                /* The rate in effect is reported, and within a factor 2 of the request (sensor / round(sensor/hz)). */
                CHECK_MSG(r.r.status == 0 && r.r.ndata == 4 && eff == st.cfg.rate_hz && eff <= sensor &&
                              eff >= 0.5f * hz && eff <= 2.0f * hz && st.why == NULL,
                          "%s:%ld: SET_RATE %s: status %u eff %g", path, lineno, hzs, r.r.status, (double)eff);
            } else {
                expect_reject(&st, "SET_RATE limits vector", ORIENT_CMD_SET_RATE, arg, 4, ORIENT_REPLY_BAD_ARGUMENT);
                CHECK_MSG(st.why != NULL && strstr(st.why, "rate") != NULL, "%s:%ld: SET_RATE %s: no reason", path,
                          lineno, hzs);
            }
            nrate++;
        } else if (!strcmp(kind, "calib")) {
            orient_sensor_calib c;
            float v[12];
            const char *p = line + off;
            int n = 0;
            bool ok = !strcmp(a1, "ok");
            for (; n < 12; n++) {
                char *end;
                v[n] = strtof(p, &end);
                if (end == p) break;
                p = end;
            }
            if (n != 12) {
                CHECK_MSG(0, "%s:%ld: calib needs 12 numbers (has %d)", path, lineno, n);
                continue;
            }
            memcpy(c.offset, v, sizeof c.offset);
            memcpy(c.matrix, v + 3, sizeof c.matrix);
            CHECK_MSG((orient_cmd_calib_problem(&c) == NULL) == ok, "%s:%ld: calib %s: want %s (%s)", path, lineno,
                      a2, a1, orient_cmd_calib_problem(&c) ? orient_cmd_calib_problem(&c) : "accepted");
            for (int sensor = 0; sensor < 3; sensor++) {
                orient_cmd_state st;
                uint8_t arg[49];
                orient_cmd_init(&st, 200.0f, "sim", FW);
                arg[0] = (uint8_t)sensor;
                for (int i = 0; i < 12; i++) put_f(arg + 1 + 4 * i, v[i]);
                if (ok) {
                    orient_message m = mk(6, ORIENT_CMD_SET_CALIBRATION, arg, 49);
                    result r = run(&st, &m, NULL);
                    CHECK_MSG(r.r.status == 0 && r.act == ORIENT_ACT_CALIBRATION &&
                                  memcmp(st.cfg.calib[sensor].matrix, c.matrix, sizeof c.matrix) == 0,
                              "%s:%ld: SET_CALIBRATION %s sensor %d", path, lineno, a2, sensor);
                } else {
                    expect_reject(&st, a2, ORIENT_CMD_SET_CALIBRATION, arg, 49, ORIENT_REPLY_BAD_ARGUMENT);
                    CHECK_MSG(st.why != NULL && strstr(st.why, "calibration") != NULL, "%s:%ld: %s: no reason", path,
                              lineno, a2);
                }
            }
            ncalib++;
        } else {
            CHECK_MSG(0, "%s:%ld: unknown kind '%s'", path, lineno, kind);
        }
    }
    fclose(fp);
    CHECK_MSG(ncontent >= 10 && nrate >= 10 && ncalib >= 20, "vectors read: %d content, %d rate, %d calib", ncontent,
              nrate, ncalib);
    {
        /* The old check: the float matrix of 1e38 has an infinite determinant in float (and 1e114 in double,
         * which passed |det| >= 1e-6); the new one refuses it for its scale, without computing that product. */
        const float big = 1e38f;
        float fdet = big * big * big;
        orient_sensor_calib c = {{0, 0, 0}, {1e38f, 0, 0, 0, 1e38f, 0, 0, 0, 1e38f}};
        CHECK(isinf(fdet));
        CHECK(orient_cmd_calib_problem(&c) != NULL);
        /* Spaces around items are allowed; an empty text is not. */
        {
            uint8_t bits = 0;
            CHECK(orient_cmd_content_parse(" euler , std ", &bits) == 0 && bits == 5);
            CHECK(orient_cmd_content_parse("", &bits) == -1 && orient_cmd_content_parse(NULL, &bits) == -1);
        }
    }
}

int main(void)
{
    const uint16_t one = 1;
    if (*(const uint8_t *)&one != 1) {
        fprintf(stderr, "test_command: assumes a little-endian machine for its float arguments\n");
        return 1;
    }
    test_each_command();
    test_calibration();
    test_frame_accounting();
    test_random_commands();
    test_random_bytes();
    test_end_to_end();
    test_limits_vectors();
    return check_report("test_command");
}
