/* SPDX-License-Identifier: MIT */
/*
 * orientd - the Orient board program (README.md; wire protocol in docs/PROTOCOL.md; flags: orientd --help).
 *
 *   orientd --replay TRACE ...   run the estimator over a trace (replay.c, CONVENTIONS.md "Replay contract")
 *   orientd --demo               show the rotation core at work (demo.c)
 *   orientd --imu PART ...       own an IMU and stream orientation frames (this file)
 *
 * Streaming: samples come from a real IMU on /dev/i2c-N through the drivers (firmware/drivers), timestamped at
 * the data-ready edge (libgpiod kernel timestamp; a timer at the sample rate without a GPIO line), or from a
 * register-level simulated IMU (sim/devices, --imu sim --trace FILE) through the SAME drivers, timestamped in trace
 * time: the trace is held at its first row while the driver starts the part, so row k is the k-th sample and the
 * estimator sees what --replay sees (docs/PROTOCOL.md, "What orientd sends"). --sim-fault injects the simulator's
 * faults at trace times. Each sample is calibrated and mounted (calib.h), fed to the estimator (orient/ahrs.h), and every
 * Nth one (N = sensor rate / output rate) becomes an ORIENTATION frame (+ SAMPLE frame if asked). Commands are read
 * from the same port without blocking and answered (firmware/protocol/command.c); STATUS goes out periodically.
 * One thread, one poll() loop. SIGINT/SIGTERM end it cleanly: queued frames are flushed (bounded), the GPIO line
 * released, the tty restored, the pty link removed, exit status 0.
 *
 * Output pacing: in real time (hardware, or --imu sim --realtime) a port that cannot keep up loses whole frames
 * (counted in STATUS tx_dropped_frames); with --fast the simulation waits for the port instead, so nothing is lost.
 */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "orient/calib.h"
#include "orient/linux/clock.h"
#include "orient/command.h"
#include "demo.h"
#include "orient/frame.h"
#include "orient/linux/gpio.h"
#include "orient/linux/i2c.h"
#include "orient/imu.h"
#include "orient/linux/notify.h"
#include "options.h"
#include "orient/ahrs.h"
#include "orient/euler.h"
#include "orient/mat3.h"
#include "orient/quat.h"
#include "orient/select.h"
#include "replay.h"
#include "orient/linux/serial.h"
#include "orient/version.h"
#include "simimu.h"
#include "trace.h"

#define MAX_BATCH 64          /* samples per FIFO drain */
#define CLOSE_FLUSH_MS 1000   /* how long shutdown waits for queued frames to leave */
#define DEFAULT_HW_RATE 200.0 /* Hz, when neither --rate nor a trace gives one */

static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

typedef struct {
    orientd_options opt;
    /* sensor */
    bool sim;
    simimu *simdev;
    orient_sim_row *rows;
    size_t nrows;
    orient_sim_table table;
    /* The simulated part starts (reset waits, configuration) in simulated time while the source holds the trace's
     * first row; then row k is served at simulated time src_shift + rows[k].t, so the first sample the driver
     * delivers is row 0, and the timeline (simulated time + t_offset) gives it the trace's own t. */
    bool src_hold;      /* start-up: serve row 0 */
    double src_shift;   /* simulated time of row 0 */
    double tl0;         /* timeline time of row 0: the trace's first t (0 where that is negative) */
    double t_offset;    /* timeline = simulated time + t_offset = tl0 - src_shift */
    double t_end;       /* timeline time of the trace's last row */
    int next_fault;     /* --sim-fault: index into fault_order of the next one due */
    int fault_order[ORIENTD_MAX_FAULTS];
    orient_quat *truth; /* per row, where the trace has truth (w = NAN where not) */
    bool have_truth;
    orient_i2c i2c;
    bool i2c_open;
    orient_bus bus;
    orient_imu imu;
    bool imu_open;
    orient_drdy drdy;
    double rate, period;
    /* processing */
    orient_calib calib;
    orient_ahrs ahrs;
    uint32_t est_flags;
    orient_cmd_state cmd;
    uint32_t decim, decim_count;
    /* output */
    orient_serial port;
    bool port_open;
    orient_decoder dec;
    uint16_t seq;
    /* counters */
    uint64_t samples, outputs;
    uint32_t dropped_samples, missed_irq;
    uint32_t empty_ticks; /* timer pacing: ticks since the last sample whose read found no new sample */
    uint64_t last_sensor_us; /* the part's own timestamp of the last processed sample (where it has them) */
    bool have_sensor_us;
    uint64_t last_error_log_us;
    double last_t, first_t;
    bool have_t;
    uint64_t start_us;
    uint64_t rate_win_us, rate_win_samples;
    float measured_rate;
    uint64_t next_status_us;
    orient_notify notify;   /* systemd: READY / WATCHDOG / STOPPING */
    uint64_t wd_samples;    /* samples at the last watchdog ping: no new samples, no ping */
    bool gyro_init_pending; /* --mode gyro in the simulation: start from the truth at the next sample */
    bool done;
    bool trace_ended; /* simulation: no more trace data */
    uint64_t last_reset_log_us;
    char mag_fail[160]; /* why the magnetometer was left out at open ("" when none failed) */
    uint64_t last_reopen_us;
    bool overflow_pending;      /* a FIFO overflow was reported: said with its cost after the next samples */
    uint32_t overflow_dropped0; /* dropped_samples before them */
    const char *rate_from; /* where the requested sensor rate came from (for messages) */
    char rate_note[96];    /* the rate asked for, where the part runs at another one */
    int exit_code;
} orientd;

static orientd D; /* one instance; static because it holds the 16 KiB output ring and the FIFO buffers */

static void logmsg(const char *fmt, ...)
{
    va_list ap;
    fputs("orientd: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

/* --------------------------------------------------------------------------------------------- time */
/* "Now" on the stream's timeline, us: the simulated clock in the simulation, CLOCK_MONOTONIC on hardware. */
static uint64_t now_us(const orientd *d)
{
    if (d->sim) return (uint64_t)llround((simimu_time(d->simdev) + d->t_offset) * 1e6);
    return orient_clock_us();
}

/* --------------------------------------------------------------------------------------------- output */
/* Wait until the port can take n more bytes (--fast only) or a signal arrives. */
static void wait_for_room(orientd *d, size_t n)
{
    while (!g_stop && ORIENT_SERIAL_RING - orient_serial_pending(&d->port) < n && !d->port.peer_gone) {
        struct pollfd p = {d->port.wfd, POLLOUT, 0};
        if (poll(&p, 1, 100) > 0) (void)orient_serial_flush(&d->port);
    }
}

static void send_bytes(orientd *d, const uint8_t *b, size_t n)
{
    if (d->opt.fast) wait_for_room(d, n);
    (void)orient_serial_send(&d->port, b, n); /* a frame that does not fit is dropped whole and counted */
}

static void send_msg(orientd *d, orient_message *m, uint64_t ts_us)
{
    uint8_t fr[ORIENT_MAX_FRAME];
    size_t len;
    if (d->opt.format != ORIENTD_FORMAT_BINARY) return;
    m->h.version = ORIENT_PROTOCOL_VERSION;
    m->h.seq = d->seq++; /* a dropped frame leaves a gap in seq: that is how the receiver sees the loss */
    m->h.timestamp_us = ts_us;
    if (orient_frame_encode(m, fr, sizeof fr, &len) != ORIENT_OK) {
        logmsg("internal error: a message of type 0x%02x did not encode", m->h.type);
        return;
    }
    send_bytes(d, fr, len);
}

static void send_text(orientd *d, const char *fmt, ...)
{
    orient_message m;
    va_list ap;
    int n;
    m.h.type = ORIENT_MSG_TEXT;
    va_start(ap, fmt);
    n = vsnprintf(m.u.text.text, sizeof m.u.text.text, fmt, ap);
    va_end(ap);
    if (n < 0) return;
    m.u.text.len = (uint8_t)(n > ORIENT_TEXT_MAX ? ORIENT_TEXT_MAX : n);
    fprintf(stderr, "orientd: %s\n", m.u.text.text);
    send_msg(d, &m, now_us(d));
}

static void build_status(const orientd *d, orient_msg_status *s)
{
    const orient_imu_stats *st = d->imu_open ? orient_imu_get_stats(&d->imu) : NULL;
    memset(s, 0, sizeof *s);
    s->uptime_ms = (uint32_t)((orient_clock_us() - d->start_us) / 1000u);
    s->sample_rate_hz = d->measured_rate;
    s->output_rate_hz = d->cmd.cfg.rate_hz;
    s->samples = (uint32_t)d->samples;
    /* Samples lost = the holes in the sample timeline (process_sample). Every loss shows there: a FIFO overflow or a
     * discarded record leaves the surviving samples stamped back from the newest edge, a missed read leaves the next
     * edge late. (Adding the driver's discarded-record count or the overflow events too counted them twice.) */
    s->dropped_samples = d->dropped_samples;
    s->missed_interrupts = d->missed_irq + (uint32_t)d->drdy.missed;
    s->tx_dropped_frames = (uint32_t)d->port.tx_dropped_frames;
    s->cmd_crc_errors = d->cmd.crc_errors;
    s->cmd_rejected = d->cmd.rejected;
    /* Transfers that failed after retries: the i2c port's count on hardware, the driver's over the simulated bus. */
    s->bus_errors = d->sim ? (st ? st->bus_errors : 0) : d->i2c.errors;
    /* The flags of the last sample, as its ORIENTATION frame carried them: a sample the estimator could not use
     * (non-finite after calibration, out of order) shows as BAD_INPUT here too, instead of the flags of the last
     * sample it did use (orient_ahrs_flags), which would report a frozen estimate as healthy. */
    s->est_flags = (uint16_t)(d->samples > 0 ? d->est_flags : orient_ahrs_flags(&d->ahrs));
    /* No sample for longer than a gap (the estimator's AHRS_MAX_GAP, 0.1 s, and at least 5 periods): the estimate
     * is not being updated, whatever the last sample's flags said; STATUS says GAP until samples come again. */
    if (d->have_t) {
        double since = (double)now_us(d) * 1e-6 - d->last_t, gap = 5.0 * d->period;
        if (gap < 0.1) gap = 0.1;
        if (since > gap) s->est_flags |= (uint16_t)ORIENT_AHRS_GAP;
    }
    s->mode = d->cmd.cfg.mode;
    s->streaming = d->cmd.cfg.streaming ? 1 : 0;
    for (int i = 0; i < 3; i++) s->fw_version[i] = d->cmd.fw_version[i];
}

static void send_status(orientd *d)
{
    orient_message m;
    m.h.type = ORIENT_MSG_STATUS;
    build_status(d, &m.u.status);
    send_msg(d, &m, now_us(d));
}

static void send_reply(orientd *d, const orient_msg_reply *r)
{
    orient_message m;
    m.h.type = ORIENT_MSG_REPLY;
    m.u.reply = *r;
    send_msg(d, &m, now_us(d));
}

static float f(orient_real x)
{
    return (float)x;
}

static void emit_output(orientd *d, double t, const orient_imu_sample *cal)
{
    uint64_t ts = t > 0 ? (uint64_t)llround(t * 1e6) : 0u; /* timestamps on the wire are unsigned */
    orient_quat q = orient_ahrs_quat(&d->ahrs);
    if (d->opt.format == ORIENTD_FORMAT_TEXT) {
        char line[160];
        orient_vec3 e = orient_quat_to_rpy(q);
        const double r2d = 180.0 / 3.14159265358979323846;
        int n = snprintf(line, sizeof line, "%.6f,%.5f,%.5f,%.5f,%.5f,%.2f,%.2f,%.2f\n", t, (double)q.w,
                         (double)q.x, (double)q.y, (double)q.z, (double)e.x * r2d, (double)e.y * r2d,
                         (double)e.z * r2d);
        if (n > 0 && (size_t)n < sizeof line) send_bytes(d, (const uint8_t *)line, (size_t)n);
    } else {
        orient_message m;
        orient_msg_orientation *o = &m.u.orientation;
        m.h.type = ORIENT_MSG_ORIENTATION;
        o->content = d->cmd.cfg.content;
        o->mode = d->cmd.cfg.mode;
        o->flags = (uint16_t)d->est_flags;
        o->q[0] = f(q.w);
        o->q[1] = f(q.x);
        o->q[2] = f(q.y);
        o->q[3] = f(q.z);
        if (o->content & ORIENT_OUT_EULER) {
            orient_vec3 e = orient_quat_to_rpy(q);
            o->euler[0] = f(e.x);
            o->euler[1] = f(e.y);
            o->euler[2] = f(e.z);
        }
        if (o->content & ORIENT_OUT_BIAS) {
            orient_vec3 b = orient_ahrs_bias(&d->ahrs);
            o->bias[0] = f(b.x);
            o->bias[1] = f(b.y);
            o->bias[2] = f(b.z);
        }
        if (o->content & ORIENT_OUT_STD) {
            orient_real si, sh;
            orient_ahrs_uncertainty(&d->ahrs, &si, &sh);
            o->std[0] = f(si);
            o->std[1] = f(sh);
        }
        send_msg(d, &m, ts);
        if (d->cmd.cfg.samples) {
            orient_msg_sample *s = &m.u.sample;
            m.h.type = ORIENT_MSG_SAMPLE;
            s->content = (uint8_t)(ORIENT_SAMPLE_GYRO | ORIENT_SAMPLE_ACC | (cal->has_mag ? ORIENT_SAMPLE_MAG : 0));
            s->gyr[0] = f(cal->gyr.x);
            s->gyr[1] = f(cal->gyr.y);
            s->gyr[2] = f(cal->gyr.z);
            s->acc[0] = f(cal->acc.x);
            s->acc[1] = f(cal->acc.y);
            s->acc[2] = f(cal->acc.z);
            s->mag[0] = f(cal->mag.x);
            s->mag[1] = f(cal->mag.y);
            s->mag[2] = f(cal->mag.z);
            send_msg(d, &m, ts);
        }
    }
    d->outputs++;
    if (d->opt.count > 0 && d->outputs >= (uint64_t)d->opt.count) d->done = true;
}

/* --------------------------------------------------------------------------------------------- configuration */
static orient_calib3 calib3_from(const orient_sensor_calib *c)
{
    orient_calib3 r;
    r.offset.x = c->offset[0];
    r.offset.y = c->offset[1];
    r.offset.z = c->offset[2];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) r.m.m[i][j] = c->matrix[3 * i + j];
    }
    return r;
}

/* Rebuild the calibration applied to every sample from the command state (flags, then commands). */
static int apply_calibration(orientd *d)
{
    orient_quat q = orient_quat_make(d->cmd.cfg.mount_q[0], d->cmd.cfg.mount_q[1], d->cmd.cfg.mount_q[2],
                                     d->cmd.cfg.mount_q[3]);
    orient_mat3 mount;
    int rc = orient_mount_from_quat(q, &mount);
    if (rc != ORIENT_OK) return rc;
    d->calib.gyr = calib3_from(&d->cmd.cfg.calib[ORIENT_SENSOR_GYRO]);
    d->calib.acc = calib3_from(&d->cmd.cfg.calib[ORIENT_SENSOR_ACC]);
    d->calib.mag = calib3_from(&d->cmd.cfg.calib[ORIENT_SENSOR_MAG]);
    d->calib.mount = mount;
    return ORIENT_OK;
}

static void set_decimation(orientd *d)
{
    d->decim = orient_cmd_decimation(d->cmd.cfg.sensor_rate_hz, d->cmd.cfg.rate_hz);
    d->decim_count = 0;
}

/* The trace's truth at timeline time t (the latest row at or before t), for --mode gyro's start. */
static bool truth_at(const orientd *d, double t, orient_quat *q)
{
    size_t lo = 0, hi = d->nrows;
    if (!d->have_truth) return false;
    t -= d->tl0;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (d->rows[mid].t <= t) lo = mid; else hi = mid;
    }
    if (isnan(d->truth[lo].w)) return false;
    *q = d->truth[lo];
    return true;
}

static void reset_estimator(orientd *d)
{
    orient_ahrs_reset(&d->ahrs);
    d->gyro_init_pending = true;
}

static void apply_actions(orientd *d, uint32_t act)
{
    if (act & ORIENT_ACT_MODE) orient_ahrs_set_mode(&d->ahrs, (orient_mode)d->cmd.cfg.mode);
    if (act & ORIENT_ACT_RESET_ORIENTATION) reset_estimator(d);
    if (act & ORIENT_ACT_ZERO_HEADING) orient_ahrs_zero_heading(&d->ahrs);
    if (act & ORIENT_ACT_RATE) set_decimation(d);
    if (act & (ORIENT_ACT_MOUNTING | ORIENT_ACT_CALIBRATION)) (void)apply_calibration(d);
    if (act & ORIENT_ACT_CONTENT) d->next_status_us = now_us(d) + (uint64_t)d->cmd.cfg.status_period_ms * 1000u;
}

/* --------------------------------------------------------------------------------------------- commands */
static void service_port(orientd *d)
{
    uint8_t buf[512];
    (void)orient_serial_flush(&d->port);
    if (d->opt.format != ORIENTD_FORMAT_BINARY) return; /* commands are not accepted in text mode */
    for (int rounds = 0; rounds < 16; rounds++) {
        ssize_t n = orient_serial_read(&d->port, buf, sizeof buf);
        if (n < 0) {
            /* stdin at end of file (no more commands), or a read error: stop reading, keep streaming. */
            if (d->port.kind != ORIENT_PORT_STDIO) logmsg("commands: %s; no longer reading commands", d->port.error);
            d->port.rfd = -1;
            break;
        }
        if (n == 0) break;
        for (ssize_t i = 0; i < n; i++) {
            orient_message m;
            orient_frame_result r = orient_decoder_push(&d->dec, buf[i], &m);
            if (orient_cmd_accept_frame(&d->cmd, r, &m)) {
                orient_msg_status st;
                orient_msg_reply rep;
                uint32_t act;
                build_status(d, &st);
                if (orient_cmd_handle(&d->cmd, &m, &st, &rep, &act)) {
                    /* Say why a command was refused (the REPLY status alone does not) before its REPLY. */
                    if (rep.status == ORIENT_REPLY_BAD_ARGUMENT && d->cmd.why)
                        send_text(d, "command 0x%02x (seq %u) refused: %s", rep.cmd, (unsigned)rep.cmd_seq,
                                  d->cmd.why);
                    send_reply(d, &rep);
                }
                apply_actions(d, act);
            }
        }
    }
}

/* The reader went away (stdout closed: exit 0, like any filter) or the tty failed (exit 1, for a restart). */
static bool port_lost(orientd *d)
{
    if (!d->port.peer_gone) return false;
    if (d->port.kind == ORIENT_PORT_STDIO) {
        logmsg("output closed by the reader; stopping");
    } else {
        logmsg("port %s: %s; stopping", d->opt.port, d->port.error);
        d->exit_code = 1;
    }
    d->done = true;
    return true;
}

static void maybe_status(orientd *d)
{
    uint64_t now = now_us(d);
    if (d->samples != d->wd_samples) {
        /* The systemd watchdog is fed only while samples keep coming: a stalled sensor loop gets restarted. */
        d->wd_samples = d->samples;
        orient_notify_watchdog(&d->notify, orient_clock_us());
    }
    if (now - d->rate_win_us >= 1000000u) {
        d->measured_rate = (float)((double)(d->samples - d->rate_win_samples) * 1e6 / (double)(now - d->rate_win_us));
        d->rate_win_us = now;
        d->rate_win_samples = d->samples;
    }
    if (d->cmd.cfg.status_period_ms == 0 || now < d->next_status_us) return;
    d->next_status_us = now + (uint64_t)d->cmd.cfg.status_period_ms * 1000u;
    send_status(d);
}

/* --------------------------------------------------------------------------------------------- samples */
static void process_sample(orientd *d, const orient_imu_sample *raw, double t)
{
    orient_imu_sample cal;
    if (d->have_t && t - d->last_t > 1.5 * d->period) {
        /* A gap in the sample times (sensor timestamps, or edges far apart): the samples in between are lost.
         * Except, with the timer as data-ready, the one-period hole each empty tick leaves: the tick was not locked
         * to the part's clock (a part a little slower than the timer, or a late tick that took the next sample
         * early), so nothing was lost there. */
        uint32_t holes = (uint32_t)llround((t - d->last_t) / d->period) - 1u;
        d->dropped_samples += holes > d->empty_ticks ? holes - d->empty_ticks : 0u;
    }
    d->empty_ticks = 0;
    if (d->have_t && !(t > d->last_t)) t = d->last_t + 1e-6; /* keep time strictly increasing for the estimator */
    if (!d->have_t) d->first_t = t;
    d->have_t = true;
    d->last_t = t;
    d->samples++;
    if (d->cmd.calibrating) {
        const float g[3] = {f(raw->gyr.x), f(raw->gyr.y), f(raw->gyr.z)};
        const float a[3] = {f(raw->acc.x), f(raw->acc.y), f(raw->acc.z)};
        const float mg[3] = {f(raw->mag.x), f(raw->mag.y), f(raw->mag.z)};
        orient_msg_reply rep;
        uint32_t act;
        if (orient_cmd_cal_sample_mag(&d->cmd, t, g, a, raw->has_mag ? mg : NULL, &rep, &act)) {
            send_reply(d, &rep);
            apply_actions(d, act);
        }
    }
    if (d->gyro_init_pending && d->cmd.cfg.mode == ORIENT_MODE_GYRO) {
        /* As the replay contract: gyro-only integration starts from the truth (at this first sample's time,
         * since the driver's start-up took simulated time after the trace's first row). */
        orient_quat q0;
        if (truth_at(d, t, &q0)) orient_ahrs_set_quat(&d->ahrs, q0);
    }
    d->gyro_init_pending = false;
    cal = orient_calib_apply(&d->calib, *raw);
    d->est_flags = orient_ahrs_update(&d->ahrs, t, cal.gyr, &cal.acc, cal.has_mag ? &cal.mag : NULL);
    if (d->cmd.cfg.streaming && ++d->decim_count >= d->decim) {
        d->decim_count = 0;
        emit_output(d, t, &cal);
    }
    if (d->opt.duration > 0 && t - d->first_t >= d->opt.duration) d->done = true;
}

/* The IMU was found closed (it reset itself and could not be configured again): open it anew, at most once a
 * second, with the configuration it had. */
static void reopen_imu(orientd *d)
{
    uint64_t now = orient_clock_us();
    orient_imu_part part = d->imu.fixed.part;
    uint8_t addr = d->imu.fixed.addr;
    orient_imu_config cfg = d->imu.fixed.cfg;
    int rc;
    if (now - d->last_reopen_us < 1000000u) return;
    d->last_reopen_us = now;
    rc = orient_imu_open(&d->imu, part, &d->bus, addr, &cfg);
    if (rc == ORIENT_OK)
        send_text(d, "IMU opened again after it had failed");
    else
        logmsg("IMU open again failed: %s (%s); retrying every second", orient_strerror(rc),
               orient_imu_error_detail(&d->imu));
}

/* Read everything the IMU has (up to MAX_BATCH * 8 samples) and timestamp it: the newest sample at t_last, earlier
 * ones one period apart (or by the sensor's own timestamps where it has them). Samples returned together with an
 * error are valid (imu.h) and are processed like the others. */
static void read_imu(orientd *d, double t_last)
{
    static orient_imu_sample buf[MAX_BATCH * 8];
    size_t total = 0;
    int last_rc = ORIENT_OK;
    for (int rounds = 0; rounds < 8; rounds++) {
        size_t n = 0;
        int rc = orient_imu_read(&d->imu, buf + total, MAX_BATCH, &n);
        total += n;
        last_rc = rc;
        if (rc == ORIENT_EOVERFLOW) {
            /* Before the first sample was processed, the FIFO filled during the driver's start-up (the part's FIFO
             * is reset before the magnetometer is set up, which takes longer than 2 KB of FIFO lasts at 4-8 kHz;
             * in the simulation those records are copies of the held first row). Nothing of the stream is lost
             * then: it starts at the first sample processed. Later, an overflow leaves a hole in the sample
             * timeline that process_sample counts in dropped_samples; the line says how many. */
            if (d->have_t) {
                d->overflow_pending = true;
                d->overflow_dropped0 = d->dropped_samples;
            }
        } else if (rc == ORIENT_ESTATE && d->imu.state.open) {
            /* A recovery, not a failure: the part had reset itself and the driver configured it again (stats
             * .resets counts it). Its FIFO restarted empty, so the read is over; said at most once a second. */
            uint64_t now = orient_clock_us();
            if (now - d->last_reset_log_us >= 1000000u) {
                d->last_reset_log_us = now;
                send_text(d, "%s", orient_imu_error_detail(&d->imu));
            }
            break;
        } else if (rc != ORIENT_OK) {
            /* Counted by the bus/driver; said at most once a second so that a dead bus does not flood stderr. */
            uint64_t now = orient_clock_us();
            if (now - d->last_error_log_us >= 1000000u) {
                d->last_error_log_us = now;
                logmsg("IMU read failed: %s (%s)%s%s", orient_strerror(rc), orient_imu_error_detail(&d->imu),
                       (!d->sim && d->i2c.error[0]) ? ": " : "", (!d->sim && d->i2c.error[0]) ? d->i2c.error : "");
            }
            if (rc == ORIENT_ESTATE) reopen_imu(d); /* not open: it failed to come back after a reset */
            break;
        }
        if (n < MAX_BATCH) break; /* drained */
    }
    /* A timer tick that read the part fine and found nothing new (see process_sample); a failed read is not one. */
    if (!d->sim && d->drdy.kind == ORIENT_DRDY_TIMER && total == 0 && last_rc == ORIENT_OK) d->empty_ticks++;
    /* More samples than periods since the last one (the part's clock runs fast, or its FIFO was filled faster than
     * real time): spread them evenly up to the newest edge instead of piling them up at the last sample's time.
     * The same where the part timestamps its samples and the newest is put at t_last: a timer tick is not the
     * newest sample's edge, so an earlier sample can land at or before the last one processed although the part's
     * clock says it is newer (it is spread too, not dropped). */
    static double tk[MAX_BATCH * 8];
    const uint64_t samples0 = d->samples;
    const double t_prev = d->last_t;
    const bool timed = total > 0 && buf[total - 1].has_time;
    double t_run = t_prev;
    uint64_t sensor = d->last_sensor_us;
    bool have_sensor = d->have_sensor_us;
    size_t nkeep = 0, first = total, j = 0;
    bool spread;
    for (size_t k = 0; k < total; k++) {
        double t;
        if (timed && buf[k].has_time) {
            t = t_last - (double)(buf[total - 1].time_us - buf[k].time_us) * 1e-6;
            /* Not newer by the part's own clock nor on the timeline: a repeated record (the simulator's
             * FIFO-overflow fault fills the FIFO with copies of the latest sample). */
            if (d->have_t && t <= t_run && have_sensor && buf[k].time_us <= sensor) {
                tk[k] = (double)NAN;
                continue;
            }
            sensor = buf[k].time_us;
            have_sensor = true;
        } else {
            t = t_last - (double)(total - 1 - k) * d->period;
        }
        tk[k] = t;
        if (t > t_run) t_run = t;
        if (first == total) first = k;
        nkeep++;
    }
    /* Compared at the wire's resolution (1 us): a sample a few ns after the last one would go out with the same
     * timestamp_us. */
    spread = nkeep > 0 && d->have_t && t_last > t_prev + 2e-6 && tk[first] < t_prev + 1e-6;
    for (size_t k = 0; k < total && !d->done; k++) {
        double t = tk[k];
        if (isnan(t)) continue;
        j++;
        if (spread) t = t_prev + (t_last - t_prev) * (double)j / (double)nkeep;
        if (d->sim && t < d->tl0 - 1e-9) {
            /* Before row 0: a copy of the held first row that the part sampled while starting up, not data. */
            continue;
        }
        if (d->sim && t > d->t_end + 1e-9) {
            /* Past the trace's last row the simulated part only repeats it: the data has ended. */
            d->trace_ended = true;
            break;
        }
        process_sample(d, &buf[k], t);
        if (buf[k].has_time) {
            d->last_sensor_us = buf[k].time_us;
            d->have_sensor_us = true;
        }
    }
    if (d->overflow_pending && d->samples > samples0) {
        /* The samples after the overflow have been placed: the hole they left is what it cost. */
        uint32_t lost = d->dropped_samples - d->overflow_dropped0;
        d->overflow_pending = false;
        if (lost > 0)
            send_text(d, "IMU FIFO overflow (FIFO reset): %u samples lost", (unsigned)lost);
        else
            send_text(d, "IMU FIFO overflow (FIFO reset): no sample lost (no hole in the sample times)");
    }
}

/* --------------------------------------------------------------------------------------------- faults */
/* --sim-fault entries in time order (insertion sort: at most ORIENTD_MAX_FAULTS, stable for equal times). */
static void sort_faults(orientd *d)
{
    for (int i = 0; i < d->opt.nfaults; i++) {
        int j = i;
        while (j > 0 && d->opt.faults[d->fault_order[j - 1]].t > d->opt.faults[i].t) {
            d->fault_order[j] = d->fault_order[j - 1];
            j--;
        }
        d->fault_order[j] = i;
    }
    d->next_fault = 0;
}

/* Inject the faults due up to simulated time ts (each at its own time on the timeline). */
static void inject_faults(orientd *d, double ts)
{
    while (d->next_fault < d->opt.nfaults) {
        const orientd_fault *fl = &d->opt.faults[d->fault_order[d->next_fault]];
        double at = fl->t - d->t_offset;
        if (at > ts || (d->src_hold && fl->t >= d->tl0)) break;
        simimu_advance(d->simdev, at);
        switch (fl->kind) {
        case ORIENTD_FAULT_NACK: (void)simimu_inject(d->simdev, SIMIMU_FAULT_NACK, fl->arg); break;
        case ORIENTD_FAULT_SHORT_READ: (void)simimu_inject(d->simdev, SIMIMU_FAULT_SHORT_READ, fl->arg); break;
        case ORIENTD_FAULT_DRDY_HIGH: (void)simimu_inject(d->simdev, SIMIMU_FAULT_DRDY_STUCK_HIGH, 0); break;
        case ORIENTD_FAULT_DRDY_LOW: (void)simimu_inject(d->simdev, SIMIMU_FAULT_DRDY_STUCK_LOW, 0); break;
        case ORIENTD_FAULT_OVERFLOW: (void)simimu_inject(d->simdev, SIMIMU_FAULT_FIFO_OVERFLOW, 0); break;
        case ORIENTD_FAULT_RESET: (void)simimu_inject(d->simdev, SIMIMU_FAULT_RESET, 0); break;
        case ORIENTD_FAULT_CLEAR: simimu_clear_faults(d->simdev); break;
        }
        d->next_fault++;
    }
}

/* --------------------------------------------------------------------------------------------- setup */
static uint8_t default_addr(orient_imu_part part)
{
    /* MPU-6050/6500/9250: AD0 low (PS-MPU-6000A 9.2); ICM-42688-P: AP_AD0 low (DS-000347 9.6); LSM6DSO: SA0 low
     * (DS12140 6.1.1), as on most breakout boards. */
    return part == ORIENT_IMU_LSM6DSO ? 0x6A : 0x68;
}

/* The simulated part's data source: the trace rows (zero-order hold), held at the first row during start-up, then
 * shifted in time so that row k is served at simulated time src_shift + rows[k].t. The microsecond added to the
 * look-up keeps a sample due exactly at a row's time on that row despite rounding (the simulated clock counts ns). */
static int trace_source(void *ctx, double t, orient_sim_input *out)
{
    orientd *d = ctx;
    return orient_sim_table_source(&d->table, d->src_hold ? d->rows[0].t : t - d->src_shift + 1e-6, out);
}

/* The median of the intervals between the rows' times (n >= 2), or -1 without memory. */
static double median_dt(const orient_sim_row *rows, size_t n)
{
    double *dt = malloc((n - 1) * sizeof *dt), m;
    if (!dt) return -1.0;
    for (size_t i = 1; i < n; i++) dt[i - 1] = rows[i].t - rows[i - 1].t;
    m = orient_select_kth(dt, n - 1, (n - 1) / 2);
    free(dt);
    return m;
}

static int load_trace(orientd *d)
{
    static orient_trace tr;
    orient_trace_sample s;
    size_t cap = 0;
    int rc;
    orient_vec3 last_g = {0, 0, 0}, last_a = {0, 0, ORIENT_R(9.80665)};
    double first = 0.0;
    if (!d->opt.trace[0]) {
        logmsg("--imu sim needs --trace FILE (a trace CSV, CONVENTIONS.md)");
        return -1;
    }
    if (orient_trace_open(&tr, d->opt.trace) != 0) {
        logmsg("%s", orient_trace_error(&tr));
        orient_trace_close(&tr);
        return -1;
    }
    while ((rc = orient_trace_next(&tr, &s)) == 1) {
        orient_sim_row *r;
        if (d->nrows == cap) {
            size_t ncap = cap ? 2 * cap : 4096;
            orient_sim_row *nr = realloc(d->rows, ncap * sizeof *nr);
            orient_quat *nq = nr ? realloc(d->truth, ncap * sizeof *nq) : NULL;
            if (nr) d->rows = nr;
            if (nq) d->truth = nq;
            if (!nr || !nq) {
                logmsg("%s: out of memory at %zu rows", d->opt.trace, d->nrows);
                orient_trace_close(&tr);
                return -1;
            }
            cap = ncap;
        }
        if (d->nrows == 0) {
            first = s.t;
            d->tl0 = s.t > 0 ? s.t : 0.0; /* timestamps on the wire are unsigned */
        }
        d->truth[d->nrows] = s.has_truth ? s.truth : orient_quat_make(NAN, 0, 0, 0);
        if (s.has_truth) d->have_truth = true;
        r = &d->rows[d->nrows++];
        memset(r, 0, sizeof *r);
        r->t = s.t - first;
        /* Empty gyro/acc fields ("not measured") hold the previous value: the simulated sensor keeps showing it. */
        if (s.has_gyr) last_g = s.gyr;
        if (s.has_acc) last_a = s.acc;
        r->in.gyr = last_g;
        r->in.acc = last_a;
        r->in.mag = s.mag;
        r->in.has_mag = s.has_mag;
        r->in.temp_c = 25.0;
    }
    if (rc < 0) {
        logmsg("%s", orient_trace_error(&tr));
        orient_trace_close(&tr);
        return -1;
    }
    if (d->nrows < 2) {
        logmsg("%s: a trace needs at least 2 samples for the simulated IMU (has %zu)", d->opt.trace, d->nrows);
        orient_trace_close(&tr);
        return -1;
    }
    if (d->opt.rate <= 0) {
        /* The median sample interval: (rows - 1) / span would make one long gap (a 1-hour pause in a 100 Hz trace)
         * a 3.9 Hz sensor. The t column is authoritative (CONVENTIONS.md); # rate_hz, the nominal rate, is taken
         * where it agrees with it (within 2 %: jitter, rounding of the intervals). */
        double med = median_dt(d->rows, d->nrows), est;
        if (!(med > 0)) {
            logmsg("%s: cannot infer the sample rate (out of memory); give --rate", d->opt.trace);
            orient_trace_close(&tr);
            return -1;
        }
        est = 1.0 / med;
        if (tr.rate_hz > 0 && fabs(tr.rate_hz / est - 1.0) <= 0.02) {
            d->opt.rate = tr.rate_hz;
            d->rate_from = "the trace's # rate_hz";
        } else {
            if (tr.rate_hz > 0)
                logmsg("%s: # rate_hz %g disagrees with its t column (median interval %g s, %g Hz): the sensor "
                       "runs at %g Hz (--rate sets it)", d->opt.trace, tr.rate_hz, med, est, est);
            d->opt.rate = est;
            d->rate_from = "the trace's rate (1 / its median sample interval)";
        }
    }
    orient_trace_close(&tr);
    d->table.rows = d->rows;
    d->table.n = d->nrows;
    d->t_end = d->rows[d->nrows - 1].t + d->tl0;
    return 0;
}

static int open_imu(orientd *d, orient_imu_part part, uint8_t addr)
{
    orient_imu_config cfg = orient_imu_default_config;
    int rc;
    cfg.odr_hz = (orient_real)d->opt.rate;
    cfg.use_fifo = !d->opt.no_fifo;
    if (!d->sim && d->i2c.smbus) {
        /* SMBus block transfers carry at most 32 bytes; and without I2C-block reads a FIFO cannot be drained. */
        cfg.max_burst = ORIENT_I2C_SMBUS_BLOCK;
        if (!d->i2c.smbus_block) cfg.use_fifo = false;
    }
    /* The magnetometer is used when the board has one (SET_MODE 9d may come later); without one the IMU is opened
     * alone and 9d runs as 6d (said in a TEXT line at start). */
    cfg.use_mag = true;
    cfg.lpf_hz = (orient_real)d->opt.lpf;
    rc = orient_imu_open(&d->imu, part, &d->bus, addr, &cfg);
    if (rc != ORIENT_OK && strncmp(orient_imu_error_detail(&d->imu), "magnetometer", 12) == 0) {
        /* The IMU itself answered and only the magnetometer failed: go on without it (imu.h details name the
         * device that failed). An IMU that failed is reported as such, not retried. */
        snprintf(d->mag_fail, sizeof d->mag_fail, "%s (%s)", orient_imu_error_detail(&d->imu), orient_strerror(rc));
        cfg.use_mag = false;
        rc = orient_imu_open(&d->imu, part, &d->bus, addr, &cfg);
    }
    if (rc != ORIENT_OK) {
        logmsg("%s at 0x%02x: %s (%s)%s%s", orient_imu_part_name(part), addr, orient_strerror(rc),
               orient_imu_error_detail(&d->imu), (!d->sim && d->i2c.error[0]) ? ": " : "",
               (!d->sim && d->i2c.error[0]) ? d->i2c.error : "");
        return -1;
    }
    d->imu_open = true;
    d->rate = (double)orient_imu_rate(&d->imu);
    d->period = 1.0 / d->rate;
    return 0;
}

/* The part runs at the supported rate nearest to the one asked for (--rate, or the trace's rate). A rate it cannot
 * come near (beyond its range: --rate 100000 on an 8 kHz part) is refused instead of silently clamped; a rounded
 * one is said in a TEXT line at start. */
static int check_rate(orientd *d, orient_imu_part part)
{
    double want = d->opt.rate, got = d->rate, ratio = got / want;
    const char *from = d->rate_from;
    if (!(want > 0) || !(got > 0)) return 0;
    if (ratio > 2.0 || ratio < 0.5) {
        logmsg("%s %g Hz is beyond the %s's range of output data rates: the nearest it runs at is %g Hz; ask for a "
               "rate the part supports%s", from, want, orient_imu_part_name(part), got,
               d->sim ? " (or simulate another part with --sim-part)" : "");
        return -1;
    }
    if (fabs(ratio - 1.0) > 0.005)
        snprintf(d->rate_note, sizeof d->rate_note, " (%s %g Hz: the part's nearest rate)", from, want);
    return 0;
}

static int setup(orientd *d)
{
    orient_imu_part part;
    uint8_t addr;
    orient_mat3 mount;
    orient_quat mq;
    uint8_t fw[3] = {0, 0, 0};
    unsigned a = 0, b = 0, c = 0;

    d->sim = strcmp(d->opt.imu, "sim") == 0;
    d->rate_from = "--rate";
    if (d->sim) {
        if (load_trace(d) != 0) return -1;
        d->src_hold = true;
        d->simdev = simimu_create(d->opt.sim_part, trace_source, d);
        if (!d->simdev) {
            logmsg("--sim-part: '%s' is not a simulated board (%s)", d->opt.sim_part, simimu_names());
            return -1;
        }
        d->bus = *simimu_bus(d->simdev);
        part = simimu_part(d->simdev);
        addr = simimu_addr(d->simdev);
    } else {
        part = orient_imu_part_from_name(d->opt.imu);
        if (part == ORIENT_IMU_NONE) {
            logmsg("--imu: '%s' is not a supported part (mpu6050, mpu6500, mpu9250, lsm6dso, icm42688, sim)",
                   d->opt.imu);
            return -1;
        }
        if (d->opt.nfaults > 0) {
            logmsg("--sim-fault needs --imu sim (faults are injected into the simulated part)");
            return -1;
        }
        if (d->opt.rate <= 0) {
            d->opt.rate = DEFAULT_HW_RATE;
            d->rate_from = "the default rate";
        }
        if (orient_i2c_open(&d->i2c, d->opt.bus, d->opt.smbus) != ORIENT_OK) {
            logmsg("%s", d->i2c.error);
            return -1;
        }
        d->i2c_open = true;
        d->bus = orient_i2c_bus(&d->i2c);
        addr = d->opt.addr >= 0 ? (uint8_t)d->opt.addr : default_addr(part);
    }
    if (d->opt.mount[0]) {
        if (orient_mount_parse(d->opt.mount, &mount) != ORIENT_OK) {
            logmsg("--mount: '%s' is neither an axis name like +x+y+z / -y+x+z nor qw,qx,qy,qz (unit)", d->opt.mount);
            return -1;
        }
    } else {
        mount = orient_mat3_identity();
    }
    if (d->opt.out_rate > 0 && d->opt.out_rate > d->opt.rate * 1.0001) {
        logmsg("--out-rate %g Hz is above the sensor rate %g Hz", d->opt.out_rate, d->opt.rate);
        return -1;
    }
    if (d->opt.out_rate > 0 && d->opt.out_rate < (double)ORIENT_CMD_MIN_RATE_HZ) {
        logmsg("--out-rate %g Hz is below the lowest output rate, %g Hz", d->opt.out_rate,
               (double)ORIENT_CMD_MIN_RATE_HZ);
        return -1;
    }
    {
        /* The flags' calibration passes the same check as SET_CALIBRATION (command.h). */
        static const char *const names[3] = {"gyro", "acc", "mag"};
        const orientd_floats *off[3] = {&d->opt.gyro_offset, &d->opt.acc_offset, &d->opt.mag_offset};
        const orientd_floats *mat[3] = {&d->opt.gyro_matrix, &d->opt.acc_matrix, &d->opt.mag_matrix};
        for (int s = 0; s < 3; s++) {
            orient_sensor_calib cal = {{0, 0, 0}, {1, 0, 0, 0, 1, 0, 0, 0, 1}};
            const char *why;
            if (off[s]->set) memcpy(cal.offset, off[s]->v, sizeof cal.offset);
            if (mat[s]->set) memcpy(cal.matrix, mat[s]->v, sizeof cal.matrix);
            if ((why = orient_cmd_calib_problem(&cal)) != NULL) {
                logmsg("--%s-offset / --%s-matrix: %s", names[s], names[s], why);
                return -1;
            }
        }
    }
    if (d->sim) {
        /* Faults timed before the trace's first t act on the driver's start-up (e.g. an IMU that does not answer). */
        sort_faults(d);
        d->t_offset = d->tl0 - simimu_time(d->simdev);
        inject_faults(d, simimu_time(d->simdev));
    }
    if (open_imu(d, part, addr) != 0) return -1;
    if (check_rate(d, part) != 0) return -1;
    if (d->sim) {
        /* Start-up is over: the next data-ready edge is the first sample the driver reads; it gets row 0. */
        double t1 = simimu_next_drdy(d->simdev);
        d->src_shift = t1 >= 0 ? t1 : simimu_time(d->simdev);
        d->t_offset = d->tl0 - d->src_shift;
        d->src_hold = false;
    }

    /* Command state = the configuration; flags set its initial values. */
    if (sscanf(ORIENT_VERSION_STRING, "%u.%u.%u", &a, &b, &c) == 3) {
        fw[0] = (uint8_t)a;
        fw[1] = (uint8_t)b;
        fw[2] = (uint8_t)c;
    }
    orient_cmd_init(&d->cmd, (float)d->rate, orient_imu_part_name(part), fw);
    d->cmd.cfg.streaming = !d->opt.stopped;
    d->cmd.cfg.mode = (uint8_t)d->opt.mode;
    d->cmd.cfg.content = (uint8_t)d->opt.content;
    d->cmd.cfg.samples = d->opt.samples;
    d->cmd.cfg.status_period_ms = (uint16_t)d->opt.status_period_ms;
    if (d->opt.out_rate > 0) {
        uint32_t n = orient_cmd_decimation((float)d->rate, (float)d->opt.out_rate);
        d->cmd.cfg.rate_hz = (float)d->rate / (float)n;
    }
    mq = orient_mat3_to_quat(mount);
    d->cmd.cfg.mount_q[0] = f(mq.w);
    d->cmd.cfg.mount_q[1] = f(mq.x);
    d->cmd.cfg.mount_q[2] = f(mq.y);
    d->cmd.cfg.mount_q[3] = f(mq.z);
    {
        const orientd_floats *off[3] = {&d->opt.gyro_offset, &d->opt.acc_offset, &d->opt.mag_offset};
        const orientd_floats *mat[3] = {&d->opt.gyro_matrix, &d->opt.acc_matrix, &d->opt.mag_matrix};
        for (int s = 0; s < 3; s++) {
            if (off[s]->set) memcpy(d->cmd.cfg.calib[s].offset, off[s]->v, 3 * sizeof(float));
            if (mat[s]->set) memcpy(d->cmd.cfg.calib[s].matrix, mat[s]->v, 9 * sizeof(float));
        }
    }
    d->calib = orient_calib_identity();
    if (apply_calibration(d) != ORIENT_OK) {
        logmsg("--mount: not a rotation");
        return -1;
    }
    set_decimation(d);
    orient_ahrs_init(&d->ahrs, &orient_ahrs_default_settings, (orient_mode)d->opt.mode);
    d->gyro_init_pending = true;

    /* Data-ready: a GPIO line on hardware when given, else a timer at the sample rate. */
    if (!d->sim) {
        int rc;
        if (d->opt.gpio_chip[0] && d->opt.gpio_line >= 0) {
            rc = orient_drdy_open_gpio(&d->drdy, d->opt.gpio_chip, (unsigned)d->opt.gpio_line, d->rate,
                                       d->opt.gpio_falling);
        } else {
            if (d->opt.gpio_chip[0] || d->opt.gpio_line >= 0) {
                logmsg("--gpio-chip and --gpio-line go together");
                return -1;
            }
            rc = orient_drdy_open_timer(&d->drdy, d->rate);
        }
        if (rc != ORIENT_OK) {
            logmsg("%s", d->drdy.error);
            return -1;
        }
    }
    if (orient_serial_open(&d->port, d->opt.port, d->opt.baud, d->opt.pty_link[0] ? d->opt.pty_link : NULL) !=
        ORIENT_OK) {
        logmsg("%s", d->port.error);
        return -1;
    }
    d->port_open = true;
    if (d->port.kind == ORIENT_PORT_PTY) {
        /* The path a reader opens; tests and the host tool read it from here or from the --pty-link symlink. */
        fprintf(stderr, "orientd: pty %s\n", d->port.slave_path);
        fflush(stderr);
    }
    orient_decoder_init(&d->dec);
    if (d->opt.format == ORIENTD_FORMAT_TEXT) {
        static const char header[] = "t,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg\n";
        send_bytes(d, (const uint8_t *)header, sizeof header - 1);
    } else {
        static const uint8_t delim = 0; /* a receiver that joined mid-frame resynchronizes here */
        send_bytes(d, &delim, 1);
    }
    send_text(d, "orientd %s: %s%s at 0x%02x, %.1f Hz%s, mag %s, data-ready %s, mode %s, output %.1f Hz",
              ORIENT_VERSION_STRING, d->sim ? "simulated " : "", orient_imu_part_name(part), addr, d->rate, d->rate_note,
              orient_mag_part_name(orient_imu_mag_part(&d->imu)),
              d->sim ? "simulated line" : (d->drdy.kind == ORIENT_DRDY_GPIO ? orient_drdy_api() : "timer"),
              d->opt.mode == 0 ? "gyro" : d->opt.mode == 1 ? "6d" : "9d", (double)d->cmd.cfg.rate_hz);
    if (d->opt.mode == ORIENT_MODE_9D && orient_imu_mag_part(&d->imu) == ORIENT_MAG_NONE)
        send_text(d, "mode 9d without a magnetometer: heading is not referenced%s%s", d->mag_fail[0] ? "; " : "",
                  d->mag_fail);
    orient_notify_init(&d->notify);
    (void)orient_notify_send(&d->notify, "READY=1");
    d->rate_win_us = now_us(d);
    d->next_status_us = d->rate_win_us + (uint64_t)d->cmd.cfg.status_period_ms * 1000u;
    return 0;
}

/* --------------------------------------------------------------------------------------------- loops */
/* Poll the port (commands in, frames out) for at most timeout_ms; extra is one more fd (data-ready) or -1.
 * Returns poll's revents of extra. */
static short poll_port(orientd *d, int timeout_ms, int extra)
{
    struct pollfd p[3];
    int n = 0, ie = -1;
    if (d->opt.format == ORIENTD_FORMAT_BINARY && d->port.rfd >= 0) {
        p[n].fd = d->port.rfd;
        p[n].events = POLLIN;
        p[n++].revents = 0;
    }
    if (orient_serial_pending(&d->port) > 0 && !d->port.peer_gone) {
        p[n].fd = d->port.wfd;
        p[n].events = POLLOUT;
        p[n++].revents = 0;
    }
    if (extra >= 0) {
        ie = n;
        p[n].fd = extra;
        p[n].events = POLLIN;
        p[n++].revents = 0;
    }
    if (poll(p, (nfds_t)n, timeout_ms) < 0) return 0; /* EINTR: the loop checks g_stop */
    service_port(d); /* also notices stdin at end of file, which would otherwise poll readable forever */
    return ie >= 0 ? p[ie].revents : 0;
}

static void run_sim(orientd *d)
{
    uint64_t wall0 = orient_clock_us();
    double sim0 = simimu_time(d->simdev);
    if (!d->opt.fast) {
        /* Timeline time T is paced to CLOCK_MONOTONIC wall0 + (T - t_offset - sim0): the offset lets a receiver
         * compare frame timestamps (trace time) with its own CLOCK_MONOTONIC receive times (latency). */
        long long off = (long long)wall0 - llround((d->t_offset + sim0) * 1e6);
        send_text(d, "timestamps: trace time; CLOCK_MONOTONIC_us = timestamp_us + %lld", off);
    } else {
        send_text(d, "timestamps: trace time (--fast: not paced, not tied to CLOCK_MONOTONIC)");
    }
    while (!g_stop && !d->done) {
        double tn = simimu_next_drdy(d->simdev);
        inject_faults(d, tn >= 0 ? tn : simimu_time(d->simdev) + d->period);
        tn = simimu_next_drdy(d->simdev); /* a fault may have moved or removed the edge */
        if (tn < 0) {
            /* No edge scheduled (a stuck line): read on the sample grid anyway and count the missed edge. */
            tn = simimu_time(d->simdev) + d->period;
            d->missed_irq++;
        }
        if (!d->opt.fast) {
            /* Real time: sleep until the edge is due on the wall clock, serving the port meanwhile. */
            uint64_t due = wall0 + (uint64_t)llround((tn - sim0) * 1e6);
            for (;;) {
                uint64_t now = orient_clock_us();
                if (g_stop || now >= due) break;
                (void)poll_port(d, (int)((due - now + 999) / 1000u), -1);
            }
        } else {
            service_port(d);
        }
        if (g_stop) break;
        simimu_advance(d->simdev, tn);
        read_imu(d, tn + d->t_offset);
        maybe_status(d);
        if (port_lost(d)) break;
        if (simimu_source_ended(d->simdev)) d->trace_ended = true;
        if (d->trace_ended) {
            send_text(d, "trace %s ended: %llu samples streamed from its %zu rows (t %.6f .. %.6f s)", d->opt.trace,
                      (unsigned long long)d->samples, d->nrows, d->have_t ? d->first_t : 0.0,
                      d->have_t ? d->last_t : 0.0);
            break;
        }
    }
}

static void run_hw(orientd *d)
{
    /* Without an edge for this long, read anyway (a stuck data-ready line must not stall the stream). */
    int watchdog_ms = (int)(20.0 * 1000.0 * d->period);
    uint64_t last_event = orient_clock_us();
    if (watchdog_ms < 50) watchdog_ms = 50;
    send_text(d, "timestamps: CLOCK_MONOTONIC_us = timestamp_us + 0 (the data-ready edge%s)",
              d->drdy.kind == ORIENT_DRDY_GPIO ? ", kernel timestamp" : ": timer tick");
    while (!g_stop && !d->done) {
        short rev = poll_port(d, watchdog_ms, d->drdy.fd);
        uint64_t ts_ns = 0;
        if (g_stop) break;
        if (rev & POLLIN) {
            int n = orient_drdy_read(&d->drdy, &ts_ns);
            if (n < 0) {
                logmsg("%s", d->drdy.error);
                d->exit_code = 1;
                break;
            }
            if (n > 0) {
                last_event = orient_clock_us();
                /* Without the FIFO only the newest sample is still in the data registers: the n - 1 before it
                 * are lost, which process_sample counts from the hole they leave before t. */
                read_imu(d, (double)ts_ns * 1e-9);
            }
        } else if (orient_clock_us() - last_event >= (uint64_t)watchdog_ms * 1000u) {
            uint64_t before = d->samples;
            last_event = orient_clock_us();
            read_imu(d, (double)last_event * 1e-6);
            d->missed_irq += (uint32_t)(d->samples - before);
        }
        maybe_status(d);
        if (port_lost(d)) break;
    }
}

static void shutdown_all(orientd *d)
{
    (void)orient_notify_send(&d->notify, "STOPPING=1");
    if (d->port_open) {
        if (!g_stop && d->opt.format == ORIENTD_FORMAT_BINARY) send_status(d); /* the final counters */
        orient_serial_close(&d->port, CLOSE_FLUSH_MS);
        d->port_open = false;
    }
    orient_drdy_close(&d->drdy);
    if (d->imu_open) orient_imu_close(&d->imu);
    if (d->i2c_open) orient_i2c_close(&d->i2c);
    if (d->simdev) simimu_destroy(d->simdev);
    free(d->rows);
    free(d->truth);
    d->rows = NULL;
    d->truth = NULL;
}

static int stream_main(int argc, char **argv)
{
    orientd *d = &D;
    char err[512];
    struct sigaction sa;

    memset(d, 0, sizeof *d);
    d->drdy.fd = -1;
    d->start_us = orient_clock_us();
    orientd_options_default(&d->opt);
    if (orientd_options_parse(&d->opt, argc, argv, err, sizeof err) != 0) {
        logmsg("%s", err);
        return 2;
    }
    if (d->opt.help) {
        fputs(orientd_usage(), stdout);
        return 0;
    }
    if (d->opt.version) {
        printf("orientd %s (protocol %d, data-ready %s)\n", ORIENT_VERSION_STRING, ORIENT_PROTOCOL_VERSION,
               orient_drdy_api());
        return 0;
    }
    if (!d->opt.imu[0]) {
        logmsg("--imu PART is required (or --replay / --demo); see --help");
        return 2;
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sa.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &sa, NULL); /* a reader that goes away is EPIPE on write, handled there */

    if (setup(d) != 0) {
        shutdown_all(d);
        return 1;
    }
    if (d->sim)
        run_sim(d);
    else
        run_hw(d);
    if (g_stop) fprintf(stderr, "orientd: signal received, shutting down\n");
    shutdown_all(d);
    return d->exit_code;
}

static int has_flag(int argc, char **argv, const char *flag)
{
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], flag) == 0) return 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (has_flag(argc, argv, "--replay")) return orientd_replay_main(argc, argv);
    if (has_flag(argc, argv, "--demo")) return orientd_demo_main(argc, argv);
    return stream_main(argc, argv);
}
