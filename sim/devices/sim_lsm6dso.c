/* SPDX-License-Identifier: MIT */
/*
 * sim_lsm6dso.c - simulated LSM6DSO (registers: firmware/drivers/lsm6dso.h; DS12140 sec. 9). Models:
 * power-on defaults (CTRL3_C 0x04, CTRL9_XL 0xE0), SW_RESET (busy 50 us), separate accel and gyro ODRs
 * and full scales (FS_XL codes 00/10/11/01 = 2/4/8/16 g; FS_125), accel LPF2 (CTRL1_XL.LPF2_XL_EN with
 * CTRL8_XL.HPCF_XL: ODR/4..ODR/800), little-endian output registers, STATUS_REG XLDA/GDA/TDA cleared by
 * reading the matching output registers, IF_INC, the tagged FIFO (batch data rates BDR_XL/BDR_GY,
 * 512 words, tag = TAG_SENSOR << 3 | TAG_CNT << 1, gyro and accel of one time slot share TAG_CNT; the
 * output window 0x78..0x7E pops one word per read of 0x78 and wraps from 0x7E back to 0x78), FIFO modes
 * bypass (cleared), FIFO (stop when full: FIFO_FULL_IA) and continuous (oldest word overwritten:
 * FIFO_OVR_IA, FIFO_OVR_LATCHED cleared by reading FIFO_STATUS2); trigger modes (3, 4, 7) act as
 * continuous / bypass (no trigger events). INT1: data-ready pulses of 75 us (COUNTER_BDR_REG1
 * dataready_pulsed) or a level, FIFO threshold/overrun/full as levels, H_LACTIVE polarity.
 * The TAG_PARITY bit is left 0 (not modelled; the driver does not check it).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "simdev.h"

#define FIFO_WORDS 512

typedef struct {
    simdev dev;
    uint8_t regs[128];
    uint8_t fifo_mem[FIFO_WORDS * 7];
    sim_fifo fifo;     /* of whole 7-byte words */
    uint8_t word[7];   /* the word in the output window */
    sim_ticker tick_g, tick_xl;
    uint64_t batch_g, batch_xl;
    sim_lpf lpf_a;
    uint8_t slot;      /* TAG_CNT */
    int64_t reset_until;
    int64_t pulse;
    bool ovr_latched;
    uint8_t last_g[6], last_a[6];
} sim_lsm;

static const double odr_hz[11] = {0, 12.5, 26, 52, 104, 208, 416, 833, 1666, 3333, 6667};
static const double accel_mg[4] = {0.061, 0.488, 0.122, 0.244}; /* by FS_XL code: 2, 16, 4, 8 g */
static const double gyro_mdps[4] = {8.75, 17.5, 35.0, 70.0};     /* by FS_G: 250..2000 dps */
static const double hpcf_div[8] = {4, 10, 20, 45, 100, 200, 400, 800};

static sim_lsm *L(simdev *d) { return (sim_lsm *)d; }
static const sim_lsm *CL(const simdev *d) { return (const sim_lsm *)d; }

static double rate(uint8_t ctrl) {
    unsigned c = ctrl >> 4;
    return c <= 10 ? odr_hz[c] : 0; /* 1011 (1.6 Hz) is accel low-power only: not modelled, treated as off */
}

static void lsm_restart(sim_lsm *m) {
    int64_t now = sim_now(m->dev.board);
    int64_t start = now > m->reset_until ? now : m->reset_until;
    double k = sim_clock_scale(m->dev.board);
    sim_ticker_start(&m->tick_g, start, rate(m->regs[0x11]) * k);
    sim_ticker_start(&m->tick_xl, start, rate(m->regs[0x10]) * k);
    m->batch_g = m->batch_xl = 0;
}

static void lsm_reset(simdev *d) {
    sim_lsm *m = L(d);
    memset(m->regs, 0, sizeof m->regs);
    m->regs[0x12] = 0x04; /* CTRL3_C: IF_INC */
    m->regs[0x18] = 0xE0; /* CTRL9_XL */
    m->regs[0x0F] = 0x6C;
    sim_fifo_clear(&m->fifo);
    memset(m->word, 0, sizeof m->word);
    m->lpf_a.init = false;
    m->slot = 0;
    m->pulse = -1;
    m->ovr_latched = false;
    lsm_restart(m);
}

static int fifo_mode(const sim_lsm *m) {
    int mode = m->regs[0x0A] & 7;
    if (mode == 3) return 6;              /* continuous-to-FIFO: continuous until a trigger */
    if (mode == 4 || mode == 7) return 0; /* bypass until a trigger */
    return mode;
}

static size_t level(const sim_lsm *m) { return m->fifo.len / 7; }

static void pulse(sim_lsm *m, int64_t t) {
    bool was = sim_pulse_high(m->pulse, 75000, t);
    m->pulse = t;
    if (!was) m->dev.edges++;
}

static void fifo_word(sim_lsm *m, uint8_t tag, const uint8_t data[6]) {
    int mode = fifo_mode(m);
    if (mode == 0) return;
    uint8_t w[7];
    w[0] = (uint8_t)(tag << 3 | (m->slot & 3) << 1);
    memcpy(w + 1, data, 6);
    if (level(m) >= FIFO_WORDS) {
        if (mode == 1) return; /* FIFO mode: stops when full */
        sim_fifo_drop(&m->fifo, 7);
        m->ovr_latched = true;
        m->regs[0x3B] |= 0x40; /* FIFO_OVR_IA */
    }
    (void)sim_fifo_push(&m->fifo, w, 7, false);
}

/* BDR decimation: batch this ODR sample when the batch count at bdr falls behind. */
static bool batch_due(uint64_t *batched, uint64_t k, double odr, double bdr) {
    if (!(bdr > 0) || !(odr > 0)) return false;
    if (bdr >= odr) return true;
    uint64_t want = (uint64_t)floor((double)k * bdr / odr);
    if (want > *batched) {
        *batched = want;
        return true;
    }
    return false;
}

static void gyro_tick(sim_lsm *m, int64_t t, uint64_t k) {
    orient_sim_input in;
    sim_input(m->dev.board, (double)t * 1e-9, &in);
    uint8_t c2 = m->regs[0x11];
    double mdps = (c2 & 0x02) ? 4.375 : gyro_mdps[(c2 >> 2) & 3];
    double g[3];
    sim_vec(in.gyr, g);
    for (int i = 0; i < 3; i++)
        sim_put_le(m->regs + 0x22 + 2 * i, sim_counts(g[i] * 180.0 / SIM_PI * 1000.0, mdps, -32768, 32767));
    sim_put_le(m->regs + 0x20, sim_counts((in.temp_c - 25.0) * 256.0, 1.0, -32768, 32767));
    memcpy(m->last_g, m->regs + 0x22, 6);
    m->regs[0x1E] |= 0x06; /* GDA, TDA */
    m->slot = (uint8_t)((m->slot + 1) & 3);
    m->dev.samples++;
    if (batch_due(&m->batch_g, k, rate(c2), odr_hz[(m->regs[0x09] >> 4) <= 10 ? m->regs[0x09] >> 4 : 0]))
        fifo_word(m, 0x01, m->last_g);
    if ((m->regs[0x0D] & 0x02) && (m->regs[0x0B] & 0x80)) pulse(m, t);
}

static void accel_tick(sim_lsm *m, int64_t t, uint64_t k, bool new_slot) {
    orient_sim_input in;
    sim_input(m->dev.board, (double)t * 1e-9, &in);
    uint8_t c1 = m->regs[0x10];
    double fs = rate(c1), fc = (c1 & 0x02) ? fs / hpcf_div[m->regs[0x17] >> 5] : 0;
    double a[3], af[3];
    sim_vec(in.acc, a);
    sim_lpf_step(&m->lpf_a, a, fc, fs, af);
    double mg = accel_mg[(c1 >> 2) & 3];
    for (int i = 0; i < 3; i++)
        sim_put_le(m->regs + 0x28 + 2 * i, sim_counts(af[i] / SIM_G * 1000.0, mg, -32768, 32767));
    memcpy(m->last_a, m->regs + 0x28, 6);
    m->regs[0x1E] |= 0x01; /* XLDA */
    if (new_slot) m->slot = (uint8_t)((m->slot + 1) & 3);
    if (!m->tick_g.on) m->dev.samples++;
    unsigned bx = m->regs[0x09] & 0x0F;
    if (batch_due(&m->batch_xl, k, fs, bx <= 10 ? odr_hz[bx] : 0)) fifo_word(m, 0x02, m->last_a);
    if ((m->regs[0x0D] & 0x01) && (m->regs[0x0B] & 0x80)) pulse(m, t);
}

static void lsm_advance(simdev *d, int64_t now) {
    sim_lsm *m = L(d);
    for (;;) {
        int64_t tg = m->tick_g.on ? sim_ticker_next(&m->tick_g) : INT64_MAX;
        int64_t ta = m->tick_xl.on ? sim_ticker_next(&m->tick_xl) : INT64_MAX;
        if (tg > now && ta > now) break;
        if (tg <= ta) { /* gyro first: an accel word at the same instant shares its slot */
            m->tick_g.k++;
            gyro_tick(m, tg, m->tick_g.k);
        } else {
            m->tick_xl.k++;
            accel_tick(m, ta, m->tick_xl.k, !m->tick_g.on);
        }
    }
}

static void lsm_read(simdev *d, uint8_t reg, uint8_t *buf, size_t len) {
    sim_lsm *m = L(d);
    int64_t now = sim_now(d->board);
    bool inc = (m->regs[0x12] & 0x04) != 0;
    uint8_t r = (uint8_t)(reg & 0x7F);
    for (size_t i = 0; i < len; i++) {
        uint8_t v;
        if (r == 0x78) { /* pop the next word into the output window */
            memset(m->word, 0, sizeof m->word);
            for (int k = 0; k < 7 && m->fifo.len > 0; k++) (void)sim_fifo_pop(&m->fifo, &m->word[k]);
            if (level(m) < FIFO_WORDS) m->regs[0x3B] &= (uint8_t)~0x40;
            v = m->word[0];
        } else if (r > 0x78 && r <= 0x7E) {
            v = m->word[r - 0x78];
        } else if (r == 0x3A) {
            v = (uint8_t)(level(m) & 0xFF);
        } else if (r == 0x3B) {
            size_t lv = level(m);
            uint16_t wtm = (uint16_t)(m->regs[0x07] | (m->regs[0x08] & 1) << 8);
            v = (uint8_t)((lv >> 8) & 3);
            if (wtm && lv >= wtm) v |= 0x80;
            if (m->regs[0x3B] & 0x40) v |= 0x40;
            if (lv >= FIFO_WORDS) v |= 0x20;
            if (m->ovr_latched) v |= 0x08;
            m->ovr_latched = false;
        } else if (r == 0x12) {
            v = (uint8_t)(m->regs[r] | (now < m->reset_until ? 0x01 : 0));
        } else {
            v = m->regs[r];
            if (r >= 0x22 && r <= 0x27) m->regs[0x1E] &= (uint8_t)~0x02;
            if (r >= 0x28 && r <= 0x2D) m->regs[0x1E] &= (uint8_t)~0x01;
            if (r == 0x20 || r == 0x21) m->regs[0x1E] &= (uint8_t)~0x04;
        }
        buf[i] = v;
        if (inc) r = r == 0x7E ? 0x78 : (uint8_t)((r + 1) & 0x7F);
    }
}

static void lsm_write(simdev *d, uint8_t reg, const uint8_t *buf, size_t len) {
    sim_lsm *m = L(d);
    int64_t now = sim_now(d->board);
    bool inc = (m->regs[0x12] & 0x04) != 0;
    uint8_t r = (uint8_t)(reg & 0x7F);
    for (size_t i = 0; i < len; i++) {
        uint8_t v = buf[i];
        bool ro = r == 0x0F || (r >= 0x1A && r <= 0x2D) || (r >= 0x35 && r <= 0x3B) || r >= 0x78;
        if (!ro) {
            if (r == 0x12 && (v & 0x01)) { /* SW_RESET */
                m->reset_until = now + 50000;
                lsm_reset(d);
                return;
            }
            m->regs[r] = r == 0x12 ? (uint8_t)(v & 0x7E) : v; /* BOOT/SW_RESET self-clear */
            if (r == 0x10 || r == 0x11) lsm_restart(m);
            if (r == 0x0A && fifo_mode(m) == 0) {
                sim_fifo_clear(&m->fifo);
                m->regs[0x3B] = 0;
                m->ovr_latched = false;
            }
        }
        if (inc) r = (uint8_t)((r + 1) & 0x7F);
    }
}

static int lsm_line(const simdev *d, int64_t now) {
    const sim_lsm *m = CL(d);
    uint8_t c = m->regs[0x0D];
    bool on;
    if (m->regs[0x0B] & 0x80)
        on = sim_pulse_high(m->pulse, 75000, now);
    else
        on = ((c & 0x02) && (m->regs[0x1E] & 0x02)) || ((c & 0x01) && (m->regs[0x1E] & 0x01));
    size_t lv = level(m);
    uint16_t wtm = (uint16_t)(m->regs[0x07] | (m->regs[0x08] & 1) << 8);
    if ((c & 0x08) && wtm && lv >= wtm) on = true;
    if ((c & 0x10) && (m->regs[0x3B] & 0x40)) on = true;
    if ((c & 0x20) && lv >= FIFO_WORDS) on = true;
    bool active_low = (m->regs[0x12] & 0x20) != 0;
    return on != active_low;
}

static int64_t lsm_next_edge(const simdev *d, int64_t now) {
    const sim_lsm *m = CL(d);
    (void)now;
    int64_t t = -1;
    if ((m->regs[0x0D] & 0x02) && m->tick_g.on) t = sim_ticker_next(&m->tick_g);
    if ((m->regs[0x0D] & 0x01) && m->tick_xl.on) {
        int64_t ta = sim_ticker_next(&m->tick_xl);
        if (t < 0 || ta < t) t = ta;
    }
    return t;
}

static void lsm_overflow(simdev *d) {
    sim_lsm *m = L(d);
    if (fifo_mode(m) == 0) return;
    for (int i = 0; i <= FIFO_WORDS / 2; i++) {
        m->slot = (uint8_t)((m->slot + 1) & 3);
        fifo_word(m, 0x01, m->last_g);
        fifo_word(m, 0x02, m->last_a);
    }
}

static uint8_t lsm_peek(const simdev *d, uint8_t reg) { return CL(d)->regs[reg & 0x7F]; }

static int64_t dev_next_tick(const simdev *d) {
    int64_t a = sim_ticker_due(&((const sim_lsm *)d)->tick_g), b = sim_ticker_due(&((const sim_lsm *)d)->tick_xl);
    return a < b ? a : b;
}

static void dev_catchup(simdev *d, int64_t now) {
    sim_ticker_catchup(&((sim_lsm *)d)->tick_g, now);
    sim_ticker_catchup(&((sim_lsm *)d)->tick_xl, now);
}

simdev *sim_lsm6dso_create(simimu *board, uint8_t addr) {
    sim_lsm *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->fifo.buf = m->fifo_mem;
    m->fifo.cap = sizeof m->fifo_mem;
    m->dev.addr = addr;
    m->dev.whoami_reg = 0x0F;
    m->dev.board = board;
    m->dev.read = lsm_read;
    m->dev.write = lsm_write;
    m->dev.next_tick = dev_next_tick;
    m->dev.catchup = dev_catchup;
    m->dev.advance = lsm_advance;
    m->dev.reset = lsm_reset;
    m->dev.line = lsm_line;
    m->dev.next_edge = lsm_next_edge;
    m->dev.overflow = lsm_overflow;
    m->dev.peek = lsm_peek;
    lsm_reset(&m->dev);
    return &m->dev;
}
