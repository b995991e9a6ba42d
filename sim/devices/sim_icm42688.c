/* SPDX-License-Identifier: MIT */
/*
 * sim_icm42688.c - simulated ICM-42688-P (registers: firmware/drivers/icm42688.h; DS-000347). Models: bank 0
 * (other banks read 0, writes ignored), power-on defaults (INTF_CONFIG0 0x30, GYRO/ACCEL_CONFIG0 0x06,
 * GYRO_ACCEL_CONFIG0 0x11, TMST_CONFIG 0x23, INT_CONFIG1 0x10, INT_SOURCE0 0x10), DEVICE_CONFIG soft
 * reset (busy 1 ms, then RESET_DONE_INT), PWR_MGMT0 gyro/accel modes (sampling at the gyro ODR when the
 * gyro is in low-noise mode, else at the accel ODR), FS and ODR codes, the UI filter as ODR/2..ODR/40,
 * data registers in SENSOR_DATA_ENDIAN order, INT_STATUS (DATA_RDY, FIFO_FULL, RESET_DONE) cleared on
 * read, the 2 KB FIFO with packet 3 (header 0x68, accel, gyro, temp/2.07, 16-bit ODR timestamp in 1 or
 * 16 us, big-endian) when FIFO_CONFIG1 enables accel and gyro (packets 1/2 not modelled), stream mode
 * (oldest packets dropped when full) or stop-on-full, FIFO_FULL_INT, FIFO_COUNT in bytes or records and
 * in either endianness, FIFO_FLUSH, reading an empty FIFO gives 0x80 (HEADER_MSG, "FIFO empty");
 * INT1 pulsed (100 us, or 8 us with INT_TPULSE_DURATION) or latched, polarity and INT_SOURCE0 enables.
 * The timestamp counter runs on the simulated clock (no sensor clock drift modelled).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "simdev.h"

#define FIFO_BYTES 2048

typedef struct {
    simdev dev;
    uint8_t regs[128];
    uint8_t fifo_mem[FIFO_BYTES];
    sim_fifo fifo;
    sim_ticker tick;
    sim_lpf lpf_g, lpf_a;
    int64_t reset_until, epoch, pulse;
    bool latched;
    uint8_t bank;
    uint8_t last_packet[16];
    bool have_packet;
} sim_icm;

/* ODR by code (GYRO_CONFIG0 / ACCEL_CONFIG0 [3:0]); 0 = reserved. */
static const double odr_hz[16] = {0, 32000, 16000, 8000, 4000, 2000, 1000, 200, 100, 50, 25, 12.5, 6.25, 3.125, 1.5625, 500};
static const double gyro_lsb[8] = {16.4, 32.8, 65.5, 131, 262, 524.3, 1048.6, 2097.2}; /* FS_SEL 0..7 */
static const double accel_lsb[4] = {2048, 4096, 8192, 16384};                          /* FS_SEL 0..3 */
static const double bw_div[8] = {2, 4, 5, 8, 10, 16, 20, 40};

static sim_icm *I(simdev *d) { return (sim_icm *)d; }
static const sim_icm *CI(const simdev *d) { return (const sim_icm *)d; }

static bool gyro_on(const sim_icm *m) { return ((m->regs[0x4E] >> 2) & 3) == 3; }
static bool accel_on(const sim_icm *m) { return (m->regs[0x4E] & 3) >= 2; }
static double rate(const sim_icm *m) {
    if (gyro_on(m)) return odr_hz[m->regs[0x4F] & 0x0F];
    if (accel_on(m)) return odr_hz[m->regs[0x50] & 0x0F];
    return 0;
}

static void icm_restart(sim_icm *m) {
    int64_t now = sim_now(m->dev.board);
    int64_t start = now > m->reset_until ? now : m->reset_until;
    sim_ticker_start(&m->tick, start, rate(m) * sim_clock_scale(m->dev.board));
}

static void icm_reset(simdev *d) {
    sim_icm *m = I(d);
    memset(m->regs, 0, sizeof m->regs);
    m->regs[0x4C] = 0x30;
    m->regs[0x4D] = 0x91;
    m->regs[0x4F] = 0x06;
    m->regs[0x50] = 0x06;
    m->regs[0x52] = 0x11;
    m->regs[0x53] = 0x0D;
    m->regs[0x54] = 0x23;
    m->regs[0x64] = 0x10;
    m->regs[0x65] = 0x10;
    m->regs[0x75] = 0x47;
    m->regs[0x2D] = 0x10; /* RESET_DONE_INT */
    m->bank = 0;
    m->epoch = sim_now(d->board);
    sim_fifo_clear(&m->fifo);
    m->lpf_g.init = m->lpf_a.init = false;
    m->latched = false;
    m->pulse = -1;
    m->have_packet = false;
    icm_restart(m);
}

static void raise_events(sim_icm *m, uint8_t bits, int64_t t) {
    m->regs[0x2D] |= bits;
    if (!(bits & m->regs[0x65])) return;
    int64_t width = (m->regs[0x64] & 0x40) ? 8000 : 100000;
    bool was = m->latched || sim_pulse_high(m->pulse, width, t);
    if (m->regs[0x14] & 0x04)
        m->latched = true;
    else
        m->pulse = t;
    if (!was) m->dev.edges++;
}

static void push_packet(sim_icm *m, const uint8_t *p, int64_t t) {
    int mode = m->regs[0x16] >> 6;
    if (mode == 0) return;
    if (m->fifo.len + 16 > m->fifo.cap) {
        if (mode == 1) {
            sim_fifo_drop(&m->fifo, 16); /* stream: the oldest packet goes */
        } else {
            raise_events(m, 0x02, t);
            return;                      /* stop-on-full: the new one goes */
        }
        raise_events(m, 0x02, t);
    }
    (void)sim_fifo_push(&m->fifo, p, 16, false);
}

static void sample(sim_icm *m, int64_t t) {
    orient_sim_input in;
    double fs = rate(m);
    sim_input(m->dev.board, (double)t * 1e-9, &in);
    unsigned gbw = m->regs[0x52] & 0x0F, abw = m->regs[0x52] >> 4;
    double fcg = gbw < 8 ? fs / bw_div[gbw] : 0, fca = abw < 8 ? fs / bw_div[abw] : 0;
    double g[3], a[3], gf[3], af[3];
    sim_vec(in.gyr, g);
    sim_vec(in.acc, a);
    sim_lpf_step(&m->lpf_g, g, fcg, fs, gf);
    sim_lpf_step(&m->lpf_a, a, fca, fs, af);
    double glsb = gyro_lsb[m->regs[0x4F] >> 5], alsb = accel_lsb[(m->regs[0x50] >> 5) & 3];
    int16_t gc[3], ac[3];
    for (int i = 0; i < 3; i++) {
        /* -32768 is reserved for "no valid sample", so saturation stops at -32767 */
        gc[i] = gyro_on(m) ? sim_counts(gf[i] * 180.0 / SIM_PI, 1.0 / glsb, -32767, 32767) : INT16_MIN;
        ac[i] = accel_on(m) ? sim_counts(af[i] / SIM_G, 1.0 / alsb, -32767, 32767) : INT16_MIN;
    }
    int16_t tc = sim_counts((in.temp_c - 25.0) * 132.48, 1.0, -32768, 32767);
    bool be = (m->regs[0x4C] & 0x10) != 0;
    void (*put)(uint8_t *, int16_t) = be ? sim_put_be : sim_put_le;
    put(m->regs + 0x1D, tc);
    for (int i = 0; i < 3; i++) {
        put(m->regs + 0x1F + 2 * i, ac[i]);
        put(m->regs + 0x25 + 2 * i, gc[i]);
    }
    m->dev.samples++;
    if ((m->regs[0x5F] & 0x03) == 0x03) {
        uint8_t *p = m->last_packet;
        p[0] = 0x68;
        for (int i = 0; i < 3; i++) {
            put(p + 1 + 2 * i, ac[i]);
            put(p + 7 + 2 * i, gc[i]);
        }
        p[13] = (uint8_t)(int8_t)sim_counts((in.temp_c - 25.0) * 2.07, 1.0, -128, 127);
        /* the timestamp counts the sensor's own clock */
        uint64_t us = (uint64_t)((double)(t - m->epoch) * sim_clock_scale(m->dev.board) / 1000.0);
        uint16_t ts = (m->regs[0x54] & 0x01) ? (uint16_t)((m->regs[0x54] & 0x08) ? us / 16 : us) : 0;
        p[14] = (uint8_t)(ts >> 8);
        p[15] = (uint8_t)(ts & 0xFF);
        m->have_packet = true;
        push_packet(m, p, t);
    }
    raise_events(m, 0x08, t);
}

static void icm_advance(simdev *d, int64_t now) {
    sim_icm *m = I(d);
    if (!m->tick.on) return;
    for (int64_t t = sim_ticker_next(&m->tick); t <= now; t = sim_ticker_next(&m->tick)) {
        m->tick.k++;
        sample(m, t);
    }
}

static void icm_read(simdev *d, uint8_t reg, uint8_t *buf, size_t len) {
    sim_icm *m = I(d);
    int64_t now = sim_now(d->board);
    uint8_t r = (uint8_t)(reg & 0x7F);
    for (size_t i = 0; i < len; i++) {
        uint8_t v = 0;
        if (r == 0x76) {
            v = m->bank;
        } else if (m->bank != 0) {
            v = 0;
        } else if (r == 0x30) {
            if (!sim_fifo_pop(&m->fifo, &v)) v = 0x80;
        } else if (r == 0x2E || r == 0x2F) {
            size_t c = (m->regs[0x4C] & 0x40) ? m->fifo.len / 16 : m->fifo.len;
            bool be = (m->regs[0x4C] & 0x20) != 0;
            bool high = (r == 0x2E) == be;
            v = (uint8_t)(high ? c >> 8 : c & 0xFF);
        } else if (r == 0x11) {
            v = (uint8_t)(m->regs[r] | (now < m->reset_until ? 0x01 : 0));
        } else {
            v = m->regs[r];
            if (r == 0x2D) {
                m->regs[0x2D] = 0;
                m->latched = false;
            }
        }
        buf[i] = v;
        if (r != 0x30) r = (uint8_t)((r + 1) & 0x7F);
    }
}

static void icm_write(simdev *d, uint8_t reg, const uint8_t *buf, size_t len) {
    sim_icm *m = I(d);
    int64_t now = sim_now(d->board);
    uint8_t r = (uint8_t)(reg & 0x7F);
    for (size_t i = 0; i < len; i++, r = (uint8_t)((r + 1) & 0x7F)) {
        uint8_t v = buf[i];
        if (r == 0x76) {
            m->bank = v & 7;
            continue;
        }
        if (m->bank != 0) continue;
        bool ro = (r >= 0x1D && r <= 0x30) || (r >= 0x31 && r <= 0x3A) || r == 0x75;
        if (ro) continue;
        if (r == 0x11 && (v & 0x01)) { /* SOFT_RESET_CONFIG */
            m->reset_until = now + 1000000;
            icm_reset(d);
            return;
        }
        if (r == 0x4B) {
            if (v & 0x02) sim_fifo_clear(&m->fifo); /* FIFO_FLUSH */
            continue;
        }
        m->regs[r] = v;
        if (r == 0x4E || r == 0x4F || r == 0x50) icm_restart(m);
        if (r == 0x16 && (v >> 6) == 0) sim_fifo_clear(&m->fifo);
    }
}

static int icm_line(const simdev *d, int64_t now) {
    const sim_icm *m = CI(d);
    int64_t width = (m->regs[0x64] & 0x40) ? 8000 : 100000;
    bool asserted = m->latched || sim_pulse_high(m->pulse, width, now);
    bool active_high = (m->regs[0x14] & 0x01) != 0;
    return asserted == active_high;
}

static int64_t icm_next_edge(const simdev *d, int64_t now) {
    const sim_icm *m = CI(d);
    (void)now;
    if (!m->tick.on || !(m->regs[0x65] & 0x08)) return -1;
    return sim_ticker_next(&m->tick);
}

static void icm_overflow(simdev *d) {
    sim_icm *m = I(d);
    if (!m->have_packet) return;
    int64_t now = sim_now(d->board);
    for (int i = 0; i <= FIFO_BYTES / 16; i++) push_packet(m, m->last_packet, now);
}

static uint8_t icm_peek(const simdev *d, uint8_t reg) { return CI(d)->regs[reg & 0x7F]; }

static int64_t dev_next_tick(const simdev *d) {
    return sim_ticker_due(&((const sim_icm *)d)->tick);
}

static void dev_catchup(simdev *d, int64_t now) {
    sim_ticker_catchup(&((sim_icm *)d)->tick, now);
}

simdev *sim_icm42688_create(simimu *board, uint8_t addr) {
    sim_icm *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->fifo.buf = m->fifo_mem;
    m->fifo.cap = FIFO_BYTES;
    m->dev.addr = addr;
    m->dev.whoami_reg = 0x75;
    m->dev.board = board;
    m->dev.read = icm_read;
    m->dev.write = icm_write;
    m->dev.next_tick = dev_next_tick;
    m->dev.catchup = dev_catchup;
    m->dev.advance = icm_advance;
    m->dev.reset = icm_reset;
    m->dev.line = icm_line;
    m->dev.next_edge = icm_next_edge;
    m->dev.overflow = icm_overflow;
    m->dev.peek = icm_peek;
    icm_reset(&m->dev);
    return &m->dev;
}
