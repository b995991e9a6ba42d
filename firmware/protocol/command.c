/* SPDX-License-Identifier: MIT */
/*
 * command.c - COMMAND parsing, validation and REPLY building (see command.h, docs/PROTOCOL.md).
 * Every handler first checks the argument length and every value, and only then writes the configuration.
 */
#include "orient/command.h"

#include <math.h>

static float rd_f32(const uint8_t *p)
{
    union {
        float f;
        uint32_t u;
    } b;
    b.u = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
    return b.f;
}

static void wr_f32(uint8_t *p, float v)
{
    union {
        float f;
        uint32_t u;
    } b;
    b.f = v;
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)((b.u >> (8 * i)) & 0xFFu);
}

static bool all_finite(const float *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) return false;
    }
    return true;
}

static void identity_calib(orient_sensor_calib *c)
{
    for (int i = 0; i < 3; i++) c->offset[i] = 0.0f;
    for (int i = 0; i < 9; i++) c->matrix[i] = (i % 4 == 0) ? 1.0f : 0.0f;
}

static void cal_clear(orient_cmd_state *st)
{
    st->cal_n = 0;
    for (int i = 0; i < 6; i++) st->cal_sum[i] = st->cal_sumsq[i] = 0.0;
    for (int h = 0; h < 2; h++) {
        st->cal_half_n[h] = st->cal_mag_n[h] = 0;
        for (int i = 0; i < 3; i++) st->cal_half_acc[h][i] = st->cal_half_mag[h][i] = 0.0;
    }
}

void orient_cmd_init(orient_cmd_state *st, float sensor_rate_hz, const char *part, const uint8_t fw_version[3])
{
    orient_device_config *c = &st->cfg;
    c->streaming = false;
    c->mode = 1;
    c->content = 0;
    c->samples = false;
    c->status_period_ms = 1000;
    c->sensor_rate_hz = sensor_rate_hz;
    c->rate_hz = sensor_rate_hz;
    c->mount_q[0] = 1.0f;
    c->mount_q[1] = c->mount_q[2] = c->mount_q[3] = 0.0f;
    for (int s = 0; s < 3; s++) identity_calib(&c->calib[s]);
    for (int i = 0; i < 16; i++) st->part[i] = 0;
    for (int i = 0; part && i < 15 && part[i]; i++) st->part[i] = part[i];
    for (int i = 0; i < 3; i++) st->fw_version[i] = fw_version ? fw_version[i] : 0;
    st->crc_errors = st->rejected = 0;
    st->why = NULL;
    st->calibrating = false;
    st->cal_cmd_seq = 0;
    st->cal_seconds = 0.0f;
    st->cal_t0 = 0.0;
    st->cal_n = 0;
    cal_clear(st);
}

uint32_t orient_cmd_decimation(float sensor_rate_hz, float hz)
{
    float d;
    if (!(hz > 0.0f) || !(sensor_rate_hz > 0.0f)) return 1;
    d = sensor_rate_hz / hz + 0.5f;
    if (!(d >= 1.0f)) return 1;
    if (d > 1.0e6f) return 1000000u;
    return (uint32_t)d;
}

bool orient_cmd_accept_frame(orient_cmd_state *st, orient_frame_result r, const orient_message *msg)
{
    if (r == ORIENT_FRAME_NONE) return false;
    if (r == ORIENT_FRAME_BAD_COBS || r == ORIENT_FRAME_BAD_CRC) {
        st->crc_errors++;
        return false;
    }
    if (r != ORIENT_FRAME_OK || msg->h.type != ORIENT_MSG_COMMAND) {
        st->rejected++;
        return false;
    }
    return true;
}

static void reply_init(orient_msg_reply *reply, const orient_message *cmd, uint8_t status)
{
    reply->cmd = cmd->u.command.cmd;
    reply->status = status;
    reply->cmd_seq = cmd->h.seq;
    reply->ndata = 0;
}

static uint8_t need_len(const orient_msg_command *c, uint8_t n)
{
    return c->nargs == n ? ORIENT_REPLY_OK : ORIENT_REPLY_BAD_ARGUMENT;
}

static bool is_query(uint8_t cmd)
{
    return cmd == ORIENT_CMD_GET_VERSION || cmd == ORIENT_CMD_GET_CONFIG || cmd == ORIENT_CMD_GET_STATUS;
}

const char *orient_cmd_rate_problem(float sensor_rate_hz, float hz)
{
    if (!isfinite(hz) || !(hz > 0.0f)) return "the rate must be a positive finite number of Hz";
    if (hz < ORIENT_CMD_MIN_RATE_HZ) return "the rate is below the lowest output rate, 0.1 Hz";
    if (hz > sensor_rate_hz) return "the rate is above the sensor rate (the output is the sensor rate / N)";
    return NULL;
}

const char *orient_cmd_calib_problem(const orient_sensor_calib *c)
{
    double m[9], s = 0.0, fro2 = 0.0, adj2 = 0.0, det, cof[9];
    if (!all_finite(c->offset, 3) || !all_finite(c->matrix, 9)) return "calibration values must be finite";
    for (int i = 0; i < 3; i++) {
        if (fabs((double)c->offset[i]) > ORIENT_CAL_OFFSET_MAX) return "calibration offset beyond +-1e4";
    }
    for (int i = 0; i < 9; i++) {
        double a = fabs((double)c->matrix[i]);
        if (a > s) s = a;
    }
    if (s > ORIENT_CAL_MATRIX_MAX) return "calibration matrix entry beyond +-1000 (a sensor's scale is near 1)";
    if (s < ORIENT_CAL_MATRIX_MIN) return "calibration matrix is zero or all its entries are below 1e-3";
    /* Scaled by the largest entry, every |m| <= 1: the cofactors and the determinant cannot overflow, and the
     * condition number below does not depend on the scale. */
    for (int i = 0; i < 9; i++) {
        m[i] = (double)c->matrix[i] / s;
        fro2 += m[i] * m[i];
    }
    cof[0] = m[4] * m[8] - m[5] * m[7];
    cof[1] = m[5] * m[6] - m[3] * m[8];
    cof[2] = m[3] * m[7] - m[4] * m[6];
    cof[3] = m[2] * m[7] - m[1] * m[8];
    cof[4] = m[0] * m[8] - m[2] * m[6];
    cof[5] = m[1] * m[6] - m[0] * m[7];
    cof[6] = m[1] * m[5] - m[2] * m[4];
    cof[7] = m[2] * m[3] - m[0] * m[5];
    cof[8] = m[0] * m[4] - m[1] * m[3];
    for (int i = 0; i < 9; i++) adj2 += cof[i] * cof[i];
    det = m[0] * cof[0] + m[1] * cof[1] + m[2] * cof[2];
    /* ||M||_F ||M^-1||_F = ||M||_F ||adj M||_F / |det M|; compared without dividing (det may be 0). */
    if (!(fabs(det) * ORIENT_CAL_COND_MAX >= sqrt(fro2 * adj2)))
        return "calibration matrix is singular or nearly so (condition number above 1e4)";
    return NULL;
}

static bool item_is(const char *p, size_t n, const char *name)
{
    size_t k = 0;
    for (; k < n && name[k]; k++) {
        char ch = p[k];
        if (ch >= 'A' && ch <= 'Z') ch = (char)(ch - 'A' + 'a');
        if (ch != name[k]) return false;
    }
    return k == n && name[k] == '\0';
}

int orient_cmd_content_parse(const char *text, uint8_t *bits)
{
    uint8_t b = 0;
    int items = 0, none = 0;
    const char *p = text;
    if (!text) return -1;
    for (;;) {
        const char *s, *e;
        while (*p == ' ' || *p == '\t') p++;
        s = p;
        while (*p && *p != ',') p++;
        e = p;
        while (e > s && (e[-1] == ' ' || e[-1] == '\t')) e--;
        if (e == s) return -1; /* an empty item: "", "euler,", ",bias" */
        if (item_is(s, (size_t)(e - s), "euler")) b |= ORIENT_OUT_EULER;
        else if (item_is(s, (size_t)(e - s), "bias")) b |= ORIENT_OUT_BIAS;
        else if (item_is(s, (size_t)(e - s), "std") || item_is(s, (size_t)(e - s), "uncertainty")) b |= ORIENT_OUT_STD;
        else if (item_is(s, (size_t)(e - s), "all")) b |= ORIENT_OUT_ALL;
        else if (item_is(s, (size_t)(e - s), "none")) none++;
        else return -1;
        items++;
        if (*p == '\0') break;
        p++; /* the comma */
    }
    if (none && items > 1) return -1; /* "none" stands alone */
    *bits = b;
    return 0;
}

bool orient_cmd_handle(orient_cmd_state *st, const orient_message *cmd, const orient_msg_status *status,
                       orient_msg_reply *reply, uint32_t *actions)
{
    const orient_msg_command *c = &cmd->u.command;
    orient_device_config *cfg = &st->cfg;
    const uint8_t *a = c->args;
    uint8_t s = ORIENT_REPLY_OK;

    *actions = 0;
    st->why = NULL;
    reply_init(reply, cmd, ORIENT_REPLY_OK);
    if (cmd->h.type != ORIENT_MSG_COMMAND) {
        /* Not a command: callers filter with orient_cmd_accept_frame; answer defensively anyway. */
        st->rejected++;
        reply->status = ORIENT_REPLY_UNKNOWN_COMMAND;
        return true;
    }
    if (c->cmd < ORIENT_CMD_START || c->cmd > ORIENT_CMD_GET_STATUS) {
        st->rejected++;
        reply->status = ORIENT_REPLY_UNKNOWN_COMMAND;
        return true;
    }
    if (st->calibrating && !is_query(c->cmd)) {
        reply->status = ORIENT_REPLY_BUSY;
        return true;
    }

    switch ((orient_cmd_id)c->cmd) {
    case ORIENT_CMD_START:
    case ORIENT_CMD_STOP:
        if ((s = need_len(c, 0)) != ORIENT_REPLY_OK) break;
        if (cfg->streaming != (c->cmd == ORIENT_CMD_START)) *actions |= ORIENT_ACT_STREAMING;
        cfg->streaming = c->cmd == ORIENT_CMD_START;
        break;
    case ORIENT_CMD_SET_RATE: {
        float hz, eff;
        if ((s = need_len(c, 4)) != ORIENT_REPLY_OK) break;
        hz = rd_f32(a);
        if ((st->why = orient_cmd_rate_problem(cfg->sensor_rate_hz, hz)) != NULL) {
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        eff = cfg->sensor_rate_hz / (float)orient_cmd_decimation(cfg->sensor_rate_hz, hz);
        cfg->rate_hz = eff;
        *actions |= ORIENT_ACT_RATE;
        wr_f32(reply->data, eff);
        reply->ndata = 4;
        break;
    }
    case ORIENT_CMD_SET_CONTENT:
        if ((s = need_len(c, 4)) != ORIENT_REPLY_OK) break;
        if ((a[0] & ~ORIENT_OUT_ALL) || a[1] > 1) {
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        cfg->content = a[0];
        cfg->samples = a[1] != 0;
        cfg->status_period_ms = (uint16_t)(a[2] | (a[3] << 8));
        *actions |= ORIENT_ACT_CONTENT;
        break;
    case ORIENT_CMD_RESET_ORIENTATION:
        if ((s = need_len(c, 0)) == ORIENT_REPLY_OK) *actions |= ORIENT_ACT_RESET_ORIENTATION;
        break;
    case ORIENT_CMD_ZERO_HEADING:
        if ((s = need_len(c, 0)) == ORIENT_REPLY_OK) *actions |= ORIENT_ACT_ZERO_HEADING;
        break;
    case ORIENT_CMD_CALIBRATE_GYRO: {
        float sec;
        if ((s = need_len(c, 4)) != ORIENT_REPLY_OK) break;
        sec = rd_f32(a);
        if (!isfinite(sec) || sec < 0.1f || sec > 60.0f) {
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        st->calibrating = true;
        st->cal_cmd_seq = cmd->h.seq;
        st->cal_seconds = sec;
        cal_clear(st);
        return false; /* the reply comes when the window is over */
    }
    case ORIENT_CMD_SET_MOUNTING: {
        float q[4];
        double n2 = 0.0, n;
        if ((s = need_len(c, 16)) != ORIENT_REPLY_OK) break;
        for (int i = 0; i < 4; i++) q[i] = rd_f32(a + 4 * i);
        if (!all_finite(q, 4)) {
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        for (int i = 0; i < 4; i++) n2 += (double)q[i] * (double)q[i];
        n = sqrt(n2);
        if (fabs(n - 1.0) > 1e-3) { /* "unit within 1e-3" (PROTOCOL.md) */
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        for (int i = 0; i < 4; i++) cfg->mount_q[i] = (float)((double)q[i] / n);
        *actions |= ORIENT_ACT_MOUNTING;
        break;
    }
    case ORIENT_CMD_SET_CALIBRATION: {
        orient_sensor_calib cal;
        if ((s = need_len(c, 49)) != ORIENT_REPLY_OK) break;
        for (int i = 0; i < 3; i++) cal.offset[i] = rd_f32(a + 1 + 4 * i);
        for (int i = 0; i < 9; i++) cal.matrix[i] = rd_f32(a + 13 + 4 * i);
        if (a[0] > ORIENT_SENSOR_MAG) {
            st->why = "calibration sensor must be 0 (gyro), 1 (acc) or 2 (mag)";
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        /* Checked in double on the scaled matrix (orient_cmd_calib_problem): a matrix of 1e38 entries, whose float
         * determinant overflows, is refused like a singular one. */
        if ((st->why = orient_cmd_calib_problem(&cal)) != NULL) {
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        cfg->calib[a[0]] = cal;
        *actions |= ORIENT_ACT_CALIBRATION;
        break;
    }
    case ORIENT_CMD_GET_VERSION:
        if ((s = need_len(c, 0)) != ORIENT_REPLY_OK) break;
        reply->data[0] = ORIENT_PROTOCOL_VERSION;
        for (int i = 0; i < 3; i++) reply->data[1 + i] = st->fw_version[i];
        for (int i = 0; i < 16; i++) reply->data[4 + i] = (uint8_t)st->part[i];
        reply->ndata = 20;
        break;
    case ORIENT_CMD_GET_CONFIG:
        if ((s = need_len(c, 0)) != ORIENT_REPLY_OK) break;
        reply->data[0] = cfg->mode;
        reply->data[1] = cfg->content;
        reply->data[2] = cfg->samples ? 1 : 0;
        reply->data[3] = 0;
        wr_f32(reply->data + 4, cfg->rate_hz);
        wr_f32(reply->data + 8, cfg->sensor_rate_hz);
        for (int i = 0; i < 4; i++) wr_f32(reply->data + 12 + 4 * i, cfg->mount_q[i]);
        reply->ndata = 28;
        break;
    case ORIENT_CMD_SET_MODE:
        if ((s = need_len(c, 1)) != ORIENT_REPLY_OK) break;
        if (a[0] > 2) {
            s = ORIENT_REPLY_BAD_ARGUMENT;
            break;
        }
        if (cfg->mode != a[0]) *actions |= ORIENT_ACT_MODE;
        cfg->mode = a[0];
        break;
    case ORIENT_CMD_GET_STATUS: {
        orient_message m;
        size_t len;
        if ((s = need_len(c, 0)) != ORIENT_REPLY_OK) break;
        if (!status) {
            s = ORIENT_REPLY_FAILED;
            break;
        }
        m.h.type = ORIENT_MSG_STATUS;
        m.u.status = *status;
        if (orient_body_encode(&m, reply->data, &len) != 0 || len != ORIENT_STATUS_LEN) {
            s = ORIENT_REPLY_FAILED;
            break;
        }
        reply->ndata = (uint8_t)len;
        break;
    }
    }
    if (s != ORIENT_REPLY_OK) {
        *actions = 0;
        reply->ndata = 0;
        if (!st->why && s == ORIENT_REPLY_BAD_ARGUMENT) st->why = "wrong argument length or a value out of range";
        if (s == ORIENT_REPLY_BAD_ARGUMENT || s == ORIENT_REPLY_UNKNOWN_COMMAND) st->rejected++;
    }
    reply->status = s;
    return true;
}

static void cal_reply(orient_cmd_state *st, orient_msg_reply *reply, uint8_t status)
{
    reply->cmd = ORIENT_CMD_CALIBRATE_GYRO;
    reply->status = status;
    reply->cmd_seq = st->cal_cmd_seq;
    reply->ndata = 0;
    st->calibrating = false;
}

/* |mean of half 1 - mean of half 0| of three sums, or 0 when a half has no samples. */
static double half_drift(const double sum[2][3], const uint32_t n[2])
{
    double d2 = 0.0;
    if (n[0] == 0 || n[1] == 0) return 0.0;
    for (int i = 0; i < 3; i++) {
        double d = sum[1][i] / n[1] - sum[0][i] / n[0];
        d2 += d * d;
    }
    return sqrt(d2);
}

bool orient_cmd_cal_sample(orient_cmd_state *st, double t, const float gyr[3], const float acc[3],
                           orient_msg_reply *reply, uint32_t *actions)
{
    return orient_cmd_cal_sample_mag(st, t, gyr, acc, NULL, reply, actions);
}

bool orient_cmd_cal_sample_mag(orient_cmd_state *st, double t, const float gyr[3], const float acc[3],
                               const float mag[3], orient_msg_reply *reply, uint32_t *actions)
{
    double mean[6], var[6];
    bool rest = true;
    int half;

    *actions = 0;
    if (!st->calibrating) return false;
    if (!all_finite(gyr, 3) || (acc && !all_finite(acc, 3)) || !isfinite(t)) return false; /* skip bad input */
    if (mag && !all_finite(mag, 3)) mag = NULL; /* a bad field reading only loses the field check's sample */
    if (st->cal_n == 0) st->cal_t0 = t;
    half = t - st->cal_t0 < 0.5 * (double)st->cal_seconds ? 0 : 1;
    if (acc) {
        st->cal_half_n[half]++;
        for (int i = 0; i < 3; i++) st->cal_half_acc[half][i] += (double)acc[i];
    }
    if (mag) {
        st->cal_mag_n[half]++;
        for (int i = 0; i < 3; i++) st->cal_half_mag[half][i] += (double)mag[i];
    }
    for (int i = 0; i < 3; i++) {
        st->cal_sum[i] += (double)gyr[i];
        st->cal_sumsq[i] += (double)gyr[i] * (double)gyr[i];
        st->cal_sum[3 + i] += acc ? (double)acc[i] : 0.0;
        st->cal_sumsq[3 + i] += acc ? (double)acc[i] * (double)acc[i] : 0.0;
    }
    st->cal_n++;
    /* The window lasts the requested time and at least ORIENT_CAL_MIN_SAMPLES samples (a short window at a low
     * rate would otherwise give a meaningless mean). */
    if (t - st->cal_t0 < (double)st->cal_seconds || st->cal_n < ORIENT_CAL_MIN_SAMPLES) return false;
    for (int i = 0; i < 6; i++) {
        mean[i] = st->cal_sum[i] / st->cal_n;
        var[i] = st->cal_sumsq[i] / st->cal_n - mean[i] * mean[i];
    }
    for (int i = 0; i < 3; i++) {
        double tg = (double)ORIENT_CAL_REST_GYR_STD, ta = (double)ORIENT_CAL_REST_ACC_STD;
        if (var[i] > tg * tg || var[3 + i] > ta * ta) rest = false;
    }
    if (half_drift(st->cal_half_acc, st->cal_half_n) > (double)ORIENT_CAL_REST_ACC_DRIFT ||
        half_drift(st->cal_half_mag, st->cal_mag_n) > (double)ORIENT_CAL_REST_MAG_DRIFT)
        rest = false;
    if (!rest) {
        cal_reply(st, reply, ORIENT_REPLY_FAILED);
        return true;
    }
    cal_reply(st, reply, ORIENT_REPLY_OK);
    for (int i = 0; i < 3; i++) {
        st->cfg.calib[ORIENT_SENSOR_GYRO].offset[i] = (float)mean[i];
        wr_f32(reply->data + 4 * i, (float)mean[i]);
    }
    reply->ndata = 12;
    *actions = ORIENT_ACT_CALIBRATION;
    return true;
}

bool orient_cmd_cal_abort(orient_cmd_state *st, orient_msg_reply *reply)
{
    if (!st->calibrating) return false;
    cal_reply(st, reply, ORIENT_REPLY_FAILED);
    return true;
}
