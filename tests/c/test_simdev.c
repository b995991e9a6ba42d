/* SPDX-License-Identifier: MIT */
/*
 * test_simdev.c - the simulated devices at register level (sim/devices), through the raw bus: clock,
 * power-on defaults, auto-increment rules, status bits cleared on read, FIFO overflow modes, the low-pass
 * at its bandwidth, rounding and saturation, the zero-order-hold source, and the faults themselves.
 */
#include <math.h>
#include <string.h>
#include "check.h"
#include "simimu.h"

typedef struct {
    orient_sim_input in;
    int fail_at_call; /* 0: never */
    int calls;
} src_t;

static int source(void *ctx, double t, orient_sim_input *out) {
    src_t *c = ctx;
    (void)t;
    c->calls++;
    if (c->fail_at_call && c->calls >= c->fail_at_call) return ORIENT_EIO;
    *out = c->in;
    return 1;
}

static src_t src_still(void) {
    src_t c;
    memset(&c, 0, sizeof c);
    c.in.acc.z = (orient_real)9.80665;
    c.in.temp_c = 25;
    return c;
}

static uint8_t rd1(simimu *s, uint8_t addr, uint8_t reg) {
    uint8_t v = 0;
    CHECK(simimu_bus(s)->read_reg(simimu_bus(s)->handle, addr, reg, &v, 1) == ORIENT_OK);
    return v;
}

static int rd(simimu *s, uint8_t addr, uint8_t reg, uint8_t *buf, size_t n) {
    return simimu_bus(s)->read_reg(simimu_bus(s)->handle, addr, reg, buf, n);
}

static int wr1(simimu *s, uint8_t addr, uint8_t reg, uint8_t v) {
    return simimu_bus(s)->write_reg(simimu_bus(s)->handle, addr, reg, &v, 1);
}

static void test_create_and_clock(void) {
    CHECK(simimu_create("nope", NULL, NULL) == NULL);
    CHECK(simimu_create(NULL, NULL, NULL) == NULL);
    CHECK(strstr(simimu_names(), "lsm6dso+qmc5883l") != NULL);
    simimu *s = simimu_create("mpu9250", NULL, NULL);
    CHECK(s && simimu_part(s) == ORIENT_IMU_MPU9250 && simimu_addr(s) == 0x68);
    CHECK_NEAR(simimu_time(s), 0, 0);
    simimu_bus(s)->delay_us(simimu_bus(s)->handle, 1500);
    CHECK_NEAR(simimu_time(s), 0.0015, 1e-12);
    simimu_advance(s, 0.001); /* the past: ignored */
    CHECK_NEAR(simimu_time(s), 0.0015, 1e-12);
    simimu_advance(s, 2.0);
    CHECK_NEAR(simimu_time(s), 2.0, 1e-12);
    simimu_advance(s, (double)NAN);
    CHECK_NEAR(simimu_time(s), 2.0, 1e-12);
    CHECK(simimu_inject(s, (simimu_fault)99, 0) == ORIENT_EINVAL);
    simimu_destroy(s);
    simimu_destroy(NULL);
    CHECK(simimu_bus(NULL) == NULL && simimu_inject(NULL, SIMIMU_FAULT_NACK, 0) == ORIENT_EINVAL);
    CHECK(simimu_next_drdy(NULL) < 0 && simimu_peek(NULL, 0x68, 0) == -1);
}

static void test_mpu_defaults_and_bypass(void) {
    const char *names[] = {"mpu6050", "mpu6500", "mpu9250"};
    const uint8_t who[] = {0x68, 0x70, 0x71}, pwr[] = {0x40, 0x01, 0x01};
    for (int i = 0; i < 3; i++) {
        simimu *s = simimu_create(names[i], NULL, NULL);
        CHECK(rd1(s, 0x68, 0x75) == who[i]);
        CHECK(rd1(s, 0x68, 0x6B) == pwr[i]);
        CHECK(rd1(s, 0x68, 0x1B) == 0 && rd1(s, 0x68, 0x38) == 0);
        CHECK(wr1(s, 0x68, 0x75, 0x00) == ORIENT_OK && rd1(s, 0x68, 0x75) == who[i]); /* read-only */
        simimu_destroy(s);
    }
    simimu *s = simimu_create("mpu9250", NULL, NULL);
    uint8_t v;
    CHECK(rd(s, 0x0C, 0x00, &v, 1) == ORIENT_EBUS); /* AK8963 hidden until the bypass is on */
    CHECK(wr1(s, 0x68, 0x37, 0x02) == ORIENT_OK);
    CHECK(rd1(s, 0x0C, 0x00) == 0x48);
    CHECK(wr1(s, 0x68, 0x6A, 0x20) == ORIENT_OK); /* I2C master on: bypass no longer connects */
    CHECK(rd(s, 0x0C, 0x00, &v, 1) == ORIENT_EBUS);
    CHECK(wr1(s, 0x68, 0x6A, 0x00) == ORIENT_OK);
    /* fuse ROM only in fuse mode */
    CHECK(rd1(s, 0x0C, 0x10) == 0);
    CHECK(wr1(s, 0x0C, 0x0A, 0x0F) == ORIENT_OK && rd1(s, 0x0C, 0x10) == 0xB0);
    /* DEVICE_RESET: busy (bit 7 reads 1) for a while, then defaults */
    CHECK(wr1(s, 0x68, 0x1B, 0x18) == ORIENT_OK);
    CHECK(wr1(s, 0x68, 0x6B, 0x80) == ORIENT_OK);
    CHECK(rd1(s, 0x68, 0x6B) & 0x80);
    simimu_advance(s, simimu_time(s) + 0.002);
    CHECK(rd1(s, 0x68, 0x6B) == 0x01 && rd1(s, 0x68, 0x1B) == 0);
    simimu_destroy(s);
}

static void test_mpu_status_and_fifo_modes(void) {
    src_t src = src_still();
    for (int stop = 0; stop < 2; stop++) {
        simimu *s = simimu_create("mpu9250", source, &src);
        wr1(s, 0x68, 0x1A, (uint8_t)(0x01 | (stop ? 0x40 : 0))); /* DLPF 1: 1 kHz internal */
        wr1(s, 0x68, 0x19, 0);                                  /* 1 kHz */
        wr1(s, 0x68, 0x38, 0x11);
        wr1(s, 0x68, 0x23, 0x08); /* accel only: 6-byte records */
        wr1(s, 0x68, 0x6A, 0x44); /* FIFO on + reset */
        /* accel x ramps with time through the source: first and newest records differ */
        src.in.acc.x = 0;
        simimu_advance(s, 0.010);
        src.in.acc.x = (orient_real)9.80665;
        simimu_advance(s, 0.200); /* 200 records of 6 bytes >> 512 */
        uint8_t st = rd1(s, 0x68, 0x3A);
        CHECK(st & 0x10); /* FIFO_OFLOW_INT */
        CHECK(st & 0x01); /* DATA_RDY_INT */
        CHECK(rd1(s, 0x68, 0x3A) == 0); /* cleared by reading */
        uint8_t c[2];
        rd(s, 0x68, 0x72, c, 2);
        CHECK(((c[0] << 8) | c[1]) == 512);
        uint8_t rec[6];
        rd(s, 0x68, 0x74, rec, 6);
        int16_t ax = (int16_t)((rec[0] << 8) | rec[1]);
        if (stop) CHECK_MSG(ax == 0, "stop mode keeps the oldest: %d", ax);       /* FIFO_MODE = 1 */
        else CHECK_MSG(ax != 0, "overwrite mode keeps the newest: %d", ax);       /* bytes overwritten */
        rd(s, 0x68, 0x72, c, 2);
        CHECK(((c[0] << 8) | c[1]) == 506); /* a burst of FIFO_R_W pops */
        wr1(s, 0x68, 0x6A, 0x44);
        rd(s, 0x68, 0x72, c, 2);
        CHECK(c[0] == 0 && c[1] == 0); /* FIFO_RESET */
        simimu_destroy(s);
    }
}

static void test_lsm_rules(void) {
    src_t src = src_still();
    simimu *s = simimu_create("lsm6dso", source, &src);
    CHECK(rd1(s, 0x6A, 0x0F) == 0x6C && rd1(s, 0x6A, 0x12) == 0x04 && rd1(s, 0x6A, 0x18) == 0xE0);
    /* IF_INC off: a burst repeats the register */
    wr1(s, 0x6A, 0x10, 0x40); /* accel 104 Hz */
    wr1(s, 0x6A, 0x11, 0x40);
    wr1(s, 0x6A, 0x09, 0x44); /* batch both at 104 Hz */
    wr1(s, 0x6A, 0x0A, 0x06); /* continuous */
    wr1(s, 0x6A, 0x12, 0x00);
    uint8_t b[14];
    rd(s, 0x6A, 0x0F, b, 3);
    CHECK(b[0] == 0x6C && b[1] == 0x6C && b[2] == 0x6C);
    wr1(s, 0x6A, 0x12, 0x04);
    simimu_advance(s, 0.05); /* 5 slots: 10 words */
    CHECK(rd1(s, 0x6A, 0x1E) & 0x03); /* XLDA, GDA */
    rd(s, 0x6A, 0x22, b, 6);          /* gyro read clears GDA only */
    CHECK((rd1(s, 0x6A, 0x1E) & 0x03) == 0x01);
    rd(s, 0x6A, 0x3A, b, 2);
    CHECK(b[0] == 10 && (b[1] & 0x03) == 0);
    /* two words in one burst: the window wraps 0x7E -> 0x78 and pops the next */
    rd(s, 0x6A, 0x78, b, 14);
    CHECK((b[0] >> 3) == 0x01 && (b[7] >> 3) == 0x02); /* gyro then accel ... */
    CHECK(((b[0] >> 1) & 3) == ((b[7] >> 1) & 3));   /* ... of the same time slot */
    int16_t az = (int16_t)(b[12] | b[13] << 8);
    CHECK(az == 16393 || az == 16394); /* 1 g / 0.061 mg = 16393.4 (2 g range) */
    CHECK(rd1(s, 0x6A, 0x3A) == 8);
    /* continuous mode overflow: FIFO_OVR_IA while full, FIFO_OVR_LATCHED until FIFO_STATUS2 is read */
    simimu_advance(s, 0.05 + 4.0);
    rd(s, 0x6A, 0x3A, b, 2);
    CHECK(b[0] == 0 && (b[1] & 0x03) == 2); /* 512 words */
    CHECK((b[1] & 0x40) && (b[1] & 0x08) && (b[1] & 0x20));
    rd(s, 0x6A, 0x3B, b, 1);
    CHECK(!(b[0] & 0x08) && (b[0] & 0x40));
    wr1(s, 0x6A, 0x0A, 0x00); /* bypass empties it */
    rd(s, 0x6A, 0x3A, b, 2);
    CHECK(b[0] == 0 && b[1] == 0);
    /* FIFO mode (stop when full): full, never overrun */
    wr1(s, 0x6A, 0x0A, 0x01);
    simimu_advance(s, simimu_time(s) + 4.0);
    rd(s, 0x6A, 0x3A, b, 2);
    CHECK((b[1] & 0x03) == 2 && (b[1] & 0x20) && !(b[1] & 0x48));
    /* SW_RESET: defaults again */
    wr1(s, 0x6A, 0x12, 0x01);
    simimu_advance(s, simimu_time(s) + 0.001);
    CHECK(rd1(s, 0x6A, 0x10) == 0 && rd1(s, 0x6A, 0x0A) == 0 && rd1(s, 0x6A, 0x12) == 0x04);
    simimu_destroy(s);
}

static void test_mags(void) {
    src_t src = src_still();
    src.in.mag.x = 30;
    src.in.mag.y = -15;
    src.in.mag.z = 45;
    src.in.has_mag = true;
    simimu *s = simimu_create("lsm6dso", source, &src);
    CHECK(rd1(s, 0x1C, 0x0F) == 0x3D && rd1(s, 0x1C, 0x20) == 0x10 && rd1(s, 0x1C, 0x22) == 0x03);
    wr1(s, 0x1C, 0x20, 0x7C); /* 80 Hz */
    wr1(s, 0x1C, 0x22, 0x00); /* continuous */
    simimu_advance(s, 0.1);
    uint8_t b[7];
    rd(s, 0x1C, 0x27, b, 1);
    CHECK((b[0] & 0x08) && (b[0] & 0x80)); /* ZYXDA, and overrun: 8 readings, none read */
    rd(s, 0x1C, 0x28, b, 2); /* no auto-increment without bit 7 */
    CHECK(b[0] == b[1]);
    rd(s, 0x1C, 0x28 | 0x80, b, 6);
    int16_t x = (int16_t)(b[0] | b[1] << 8), z = (int16_t)(b[4] | b[5] << 8);
    CHECK(x == 2053 && z == 3079); /* 0.30 G * 6842 = 2052.6; 0.45 G * 6842 = 3078.9 */
    CHECK(rd1(s, 0x1C, 0x27) == 0);
    simimu_destroy(s);
    s = simimu_create("lsm6dso+qmc5883l", source, &src);
    CHECK(rd1(s, 0x0D, 0x0D) == 0xFF && rd1(s, 0x0D, 0x09) == 0);
    wr1(s, 0x0D, 0x09, 0x09); /* 100 Hz, 2 G, continuous */
    simimu_advance(s, 0.1);
    CHECK((rd1(s, 0x0D, 0x06) & 0x05) == 0x05); /* DRDY and DOR */
    uint8_t d[6];
    rd(s, 0x0D, 0x00, d, 6);
    CHECK((int16_t)(d[0] | d[1] << 8) == 3600 && (int16_t)(d[2] | d[3] << 8) == -1800);
    CHECK((rd1(s, 0x0D, 0x06) & 0x05) == 0);
    src.in.mag.x = 300; /* 3 G: beyond the 2 G range -> OVL, zeros */
    simimu_advance(s, 0.12);
    CHECK(rd1(s, 0x0D, 0x06) & 0x02);
    rd(s, 0x0D, 0x00, d, 6);
    CHECK(d[0] == 0 && d[1] == 0 && d[4] == 0);
    wr1(s, 0x0D, 0x0A, 0x40); /* roll-over: 0x06 -> 0x00 */
    uint8_t w[3];
    rd(s, 0x0D, 0x05, w, 3);
    CHECK(w[2] == rd1(s, 0x0D, 0x00));
    simimu_destroy(s);
}

static void test_quantization_and_lpf(void) {
    /* ICM-42688, 1 kHz, 2000 dps: 16.4 LSB/dps. 1 LSB = 1.0642 mrad/s: 10.4 LSB rounds to 10, 10.6 to 11. */
    src_t src = src_still();
    double lsb = 1.0 / 16.4 * 3.14159265358979323846 / 180.0;
    simimu *s = simimu_create("icm42688", source, &src);
    CHECK(wr1(s, 0x4F, 0x00, 0) == ORIENT_EBUS); /* nobody at 0x4F: NACK */
    wr1(s, 0x68, 0x52, 0xEE); /* UI filters: low-latency, no low-pass */
    wr1(s, 0x68, 0x4F, 0x06);
    wr1(s, 0x68, 0x4E, 0x0F);
    src.in.gyr.x = (orient_real)(10.4 * lsb);
    src.in.gyr.y = (orient_real)(10.6 * lsb);
    src.in.gyr.z = (orient_real)(-10.6 * lsb);
    simimu_advance(s, 0.01);
    uint8_t b[6];
    rd(s, 0x68, 0x25, b, 6);
    CHECK((int16_t)(b[0] << 8 | b[1]) == 10 && (int16_t)(b[2] << 8 | b[3]) == 11 && (int16_t)(b[4] << 8 | b[5]) == -11);
    /* low-pass at ODR/4 = 250 Hz: after a step the first output is a = 1 - exp(-2 pi 250 / 1000) of it */
    wr1(s, 0x68, 0x52, 0x11);
    wr1(s, 0x68, 0x65, 0x08); /* data-ready to INT1 (for next_drdy) */
    src.in.gyr.x = 0;
    simimu_advance(s, 0.02);
    src.in.gyr.x = (orient_real)(1000 * lsb);
    double t0 = simimu_next_drdy(s);
    CHECK(t0 > 0);
    simimu_advance(s, t0);
    rd(s, 0x68, 0x25, b, 2);
    double a = 1.0 - exp(-2.0 * 3.14159265358979323846 * 250.0 / 1000.0);
    CHECK_NEAR((int16_t)(b[0] << 8 | b[1]), 1000 * a, 1.0);
    simimu_advance(s, t0 + 0.02); /* settled */
    rd(s, 0x68, 0x25, b, 2);
    CHECK((int16_t)(b[0] << 8 | b[1]) == 1000);
    simimu_destroy(s);
}

static void test_table_source(void) {
    orient_sim_row rows[4];
    memset(rows, 0, sizeof rows);
    for (int i = 0; i < 4; i++) {
        rows[i].t = 0.01 * i;
        rows[i].in.gyr.x = (orient_real)i;
    }
    rows[1].in.has_mag = true;
    rows[1].in.mag.z = -42;
    orient_sim_table tb = {rows, 4, 0, 0, false};
    orient_sim_input in;
    CHECK(orient_sim_table_source(&tb, -1.0, &in) == 1 && in.gyr.x == 0 && !in.has_mag); /* before: first */
    CHECK(orient_sim_table_source(&tb, 0.015, &in) == 1 && in.gyr.x == 1 && in.has_mag);
    CHECK(orient_sim_table_source(&tb, 0.025, &in) == 1 && in.gyr.x == 2 && in.has_mag && in.mag.z == -42);
    CHECK(orient_sim_table_source(&tb, 0.020, &in) == 1 && in.gyr.x == 2); /* at a row: that row */
    CHECK(orient_sim_table_source(&tb, 0.005, &in) == 1 && in.gyr.x == 0); /* back in time: found again */
    CHECK(orient_sim_table_source(&tb, 0.035, &in) == 1 && in.gyr.x == 3);
    CHECK(orient_sim_table_source(&tb, 0.0401, &in) == 0 && in.gyr.x == 3); /* ended */
    orient_sim_table empty = {NULL, 0, 0, 0, false};
    CHECK(orient_sim_table_source(&empty, 0, &in) == ORIENT_EINVAL);
    /* through a device: the data registers follow the rows; end and errors are reported */
    simimu *s = simimu_create("icm42688", orient_sim_table_source, &tb);
    wr1(s, 0x68, 0x52, 0xEE);
    wr1(s, 0x68, 0x4E, 0x0F);
    simimu_advance(s, 0.0255);
    uint8_t b[2];
    rd(s, 0x68, 0x25, b, 2);
    CHECK((int16_t)(b[0] << 8 | b[1]) == 1879); /* 2 rad/s = 114.59 dps * 16.4 LSB/dps */
    CHECK(!simimu_source_ended(s));
    simimu_advance(s, 0.1);
    CHECK(simimu_source_ended(s));
    simimu_destroy(s);
    src_t src = src_still();
    src.fail_at_call = 3;
    s = simimu_create("mpu9250", source, &src);
    simimu_advance(s, 0.1);
    CHECK(simimu_source_error(s) == ORIENT_EIO);
    simimu_destroy(s);
}

static void test_faults_raw(void) {
    src_t src = src_still();
    simimu *s = simimu_create("mpu9250", source, &src);
    uint8_t b[8];
    simimu_inject(s, SIMIMU_FAULT_NACK, 2);
    CHECK(rd(s, 0x68, 0x75, b, 1) == ORIENT_EBUS && b[0] == 0xFF);
    CHECK(wr1(s, 0x68, 0x1B, 0x18) == ORIENT_EBUS);
    CHECK(rd1(s, 0x68, 0x1B) == 0); /* the NACKed write did nothing */
    CHECK(rd1(s, 0x68, 0x75) == 0x71);
    simimu_counters k = simimu_get_counters(s);
    CHECK(k.nacked == 2);
    /* short read: half the bytes, the rest 0xFF, failure; FIFO bytes are popped */
    wr1(s, 0x68, 0x1A, 0x01);
    wr1(s, 0x68, 0x23, 0x78);
    wr1(s, 0x68, 0x6A, 0x44);
    simimu_advance(s, 0.02); /* 20 records of 12 bytes at 1 kHz */
    uint8_t c[2];
    rd(s, 0x68, 0x72, c, 2);
    int before = c[0] << 8 | c[1];
    simimu_inject(s, SIMIMU_FAULT_SHORT_READ, 1);
    CHECK(rd(s, 0x68, 0x74, b, 8) == ORIENT_EBUS);
    CHECK(b[4] == 0xFF && b[7] == 0xFF);
    rd(s, 0x68, 0x72, c, 2);
    CHECK((c[0] << 8 | c[1]) == before - 4);
    CHECK(simimu_get_counters(s).cut_short == 1);
    /* wrong WHO_AM_I until cleared */
    simimu_inject(s, SIMIMU_FAULT_WRONG_WHOAMI, 0x98);
    CHECK(rd1(s, 0x68, 0x75) == 0x98);
    simimu_clear_faults(s);
    CHECK(rd1(s, 0x68, 0x75) == 0x71);
    /* self-reset mid-run: power-on defaults, FIFO empty */
    CHECK(rd1(s, 0x68, 0x23) == 0x78);
    simimu_inject(s, SIMIMU_FAULT_RESET, 0);
    CHECK(rd1(s, 0x68, 0x23) == 0 && rd1(s, 0x68, 0x6A) == 0);
    rd(s, 0x68, 0x72, c, 2);
    CHECK(c[0] == 0 && c[1] == 0);
    /* stuck lines */
    simimu_inject(s, SIMIMU_FAULT_DRDY_STUCK_HIGH, 0);
    CHECK(simimu_drdy(s) == 1 && simimu_next_drdy(s) < 0);
    simimu_inject(s, SIMIMU_FAULT_DRDY_STUCK_LOW, 0);
    CHECK(simimu_drdy(s) == 0);
    simimu_clear_faults(s);
    /* a clock jump of 100 s at 1 kHz is bounded work */
    wr1(s, 0x68, 0x1A, 0x01);
    wr1(s, 0x68, 0x19, 0);
    uint64_t s0 = simimu_get_counters(s).samples;
    simimu_advance(s, simimu_time(s) + 100.0);
    uint64_t made = simimu_get_counters(s).samples - s0;
    CHECK(made >= 4000 && made <= 4096);
    simimu_destroy(s);
}

typedef struct {
    double last;
    long calls, backwards;
} order_src;

static int order_source(void *ctx, double t, orient_sim_input *out) {
    order_src *o = ctx;
    if (o->calls++ && t < o->last) o->backwards++;
    o->last = t;
    memset(out, 0, sizeof *out);
    out->acc.z = (orient_real)9.80665;
    out->has_mag = true;
    out->mag.x = 20;
    out->temp_c = 25;
    return 1;
}

/* With two devices (IMU and magnetometer at their own rates) the source still sees time in order. */
static void test_source_order(void) {
    const char *names[] = {"mpu9250", "lsm6dso", "icm42688+qmc5883l"};
    for (int b = 0; b < 3; b++) {
        order_src o = {0, 0, 0};
        simimu *s = simimu_create(names[b], order_source, &o);
        if (b == 0) { /* MPU at 1 kHz + AK8963 at 100 Hz */
            wr1(s, 0x68, 0x1A, 0x01);
            wr1(s, 0x68, 0x37, 0x02);
            wr1(s, 0x0C, 0x0A, 0x16);
        } else if (b == 1) { /* 833 Hz + LIS3MDL 80 Hz */
            wr1(s, 0x6A, 0x10, 0x70);
            wr1(s, 0x6A, 0x11, 0x70);
            wr1(s, 0x1C, 0x20, 0x7C);
            wr1(s, 0x1C, 0x22, 0x00);
        } else { /* 1 kHz + QMC5883L 200 Hz */
            wr1(s, 0x68, 0x4E, 0x0F);
            wr1(s, 0x0D, 0x09, 0x0D);
        }
        for (int i = 0; i < 20; i++) simimu_advance(s, simimu_time(s) + 0.0537);
        simimu_advance(s, simimu_time(s) + 3.0);
        CHECK_MSG(o.calls > 1000 && o.backwards == 0, "%s: %ld calls, %ld backwards", names[b], o.calls, o.backwards);
        simimu_destroy(s);
    }
}

/* Interrupt pin modes: MPU latched until INT_STATUS is read, active-low polarity; LSM6DSO latched
 * data-ready (level until the data is read) and BDR decimation; AK8963 single measurement. */
static void test_pin_modes(void) {
    src_t src = src_still();
    simimu *s = simimu_create("mpu6500", source, &src);
    wr1(s, 0x68, 0x1A, 0x01);
    wr1(s, 0x68, 0x19, 9);    /* 100 Hz */
    wr1(s, 0x68, 0x38, 0x01); /* DATA_RDY_EN */
    wr1(s, 0x68, 0x37, 0x20); /* LATCH_INT_EN */
    double t = simimu_next_drdy(s);
    simimu_advance(s, t + 0.001);
    CHECK(simimu_drdy(s) == 1); /* still high 1 ms later: latched */
    (void)rd1(s, 0x68, 0x3A);
    CHECK(simimu_drdy(s) == 0);
    wr1(s, 0x68, 0x37, 0x80); /* pulsed, active low: idles high, pulses low */
    CHECK(simimu_drdy(s) == 1);
    t = simimu_next_drdy(s);
    simimu_advance(s, t + 10e-6);
    CHECK(simimu_drdy(s) == 0);
    simimu_advance(s, t + 100e-6);
    CHECK(simimu_drdy(s) == 1);
    simimu_destroy(s);

    s = simimu_create("lsm6dso", source, &src);
    wr1(s, 0x6A, 0x11, 0x40); /* gyro 104 Hz */
    wr1(s, 0x6A, 0x10, 0x40);
    wr1(s, 0x6A, 0x0D, 0x02); /* INT1_DRDY_G, latched (dataready_pulsed = 0) */
    simimu_advance(s, 0.02);
    CHECK(simimu_drdy(s) == 1);
    uint8_t b[6];
    rd(s, 0x6A, 0x22, b, 6);
    CHECK(simimu_drdy(s) == 0);
    /* batching gyro at 26 Hz of its 104 Hz, accel not at all: a quarter of the samples, gyro words only */
    wr1(s, 0x6A, 0x09, 0x20);
    wr1(s, 0x6A, 0x0A, 0x06);
    simimu_advance(s, 1.02);
    int lv = rd1(s, 0x6A, 0x3A);
    CHECK_MSG(lv >= 25 && lv <= 27, "%d words", lv);
    rd(s, 0x6A, 0x78, b, 1);
    CHECK((b[0] >> 3) == 0x01);
    simimu_destroy(s);

    s = simimu_create("mpu9250", source, &src);
    wr1(s, 0x68, 0x37, 0x02);
    wr1(s, 0x0C, 0x0A, 0x11); /* single measurement, 16-bit */
    simimu_advance(s, 0.005);
    CHECK(!(rd1(s, 0x0C, 0x02) & 0x01));
    simimu_advance(s, 0.010);
    CHECK(rd1(s, 0x0C, 0x02) & 0x01);           /* done after ~7.2 ms */
    CHECK((rd1(s, 0x0C, 0x0A) & 0x0F) == 0x00); /* back to power-down */
    uint8_t m[8];
    rd(s, 0x0C, 0x02, m, 8);
    CHECK(m[7] & 0x10); /* ST2.BITM mirrors 16-bit output */
    CHECK(!(rd1(s, 0x0C, 0x02) & 0x01)); /* DRDY cleared by the read */
    simimu_destroy(s);
}

int main(void) {
    test_create_and_clock();
    test_mpu_defaults_and_bypass();
    test_mpu_status_and_fifo_modes();
    test_lsm_rules();
    test_mags();
    test_quantization_and_lpf();
    test_table_source();
    test_source_order();
    test_faults_raw();
    test_pin_modes();
    return check_report("test_simdev");
}
