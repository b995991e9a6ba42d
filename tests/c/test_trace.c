/* SPDX-License-Identifier: MIT */
/*
 * test_trace.c - the strict trace reader (firmware/app/trace.h): well-formed files in every shape the conventions
 * allow, and every malformed case, each with its one-line "FILE:LINE: problem" message.
 */
/* Large-file interfaces on 32-bit systems (armhf): a trace may exceed 2 GiB, and readdir/open must not fail
 * with EOVERFLOW on a file system with 64-bit inode numbers or directory offsets. */
#define _FILE_OFFSET_BITS 64
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "trace.h"

/* Open an in-memory trace. The stream is closed by close_mem. */
static FILE *mem_open(const char *text, size_t len)
{
    /* fmemopen refuses a zero size on some C libraries; an empty file is /dev/null. */
    FILE *fp = len ? fmemopen((void *)(uintptr_t)text, len, "rb") : fopen("/dev/null", "rb");
    if (!fp) {
        perror("fmemopen");
        exit(2);
    }
    return fp;
}

/* Read a whole in-memory trace; returns the last orient_trace_next result (0 = clean end, -1 = error) or -2 when
 * open failed. *n counts samples read; msg gets the error message. */
static int read_all(const char *text, size_t len, long *n, char *msg, size_t msgcap)
{
    orient_trace tr;
    orient_trace_sample s;
    FILE *fp = mem_open(text, len);
    int r;
    *n = 0;
    msg[0] = '\0';
    if (orient_trace_open_stream(&tr, fp, "x.csv") != 0) {
        snprintf(msg, msgcap, "%s", orient_trace_error(&tr));
        orient_trace_close(&tr);
        fclose(fp);
        return -2;
    }
    while ((r = orient_trace_next(&tr, &s)) == 1) (*n)++;
    if (r < 0) snprintf(msg, msgcap, "%s", orient_trace_error(&tr));
    orient_trace_close(&tr);
    fclose(fp);
    return r;
}

/* A malformed trace must fail at open (at_open) or while reading, with a message that starts "x.csv:LINE: "
 * and contains `what`, on one line. */
static void expect_error(const char *label, const char *text, size_t len, int at_open, long line, const char *what)
{
    char msg[ORIENT_TRACE_ERROR_LEN], prefix[64];
    long n;
    int r = read_all(text, len, &n, msg, sizeof msg);
    snprintf(prefix, sizeof prefix, "x.csv:%ld: ", line);
    CHECK_MSG(at_open ? r == -2 : r == -1, "%s: result %d (want %s), message '%s'", label, r,
              at_open ? "open error" : "read error", msg);
    CHECK_MSG(strncmp(msg, prefix, strlen(prefix)) == 0, "%s: message '%s' does not start with '%s'", label, msg,
              prefix);
    CHECK_MSG(strstr(msg, what) != NULL, "%s: message '%s' does not say '%s'", label, msg, what);
    {
        const char *c;
        int ctrl = 0;
        for (c = msg; *c; c++) ctrl += (unsigned char)*c < 0x20 || *c == 0x7f;
        CHECK_MSG(ctrl == 0, "%s: message '%s' has %d control byte(s)", label, msg, ctrl);
    }
}
#define EXPECT_ERROR(label, text, at_open, line, what) \
    expect_error(label, text, sizeof(text) - 1, at_open, line, what)

#define HDR "t,gx,gy,gz,ax,ay,az\n"

static void test_odd_order_and_extras(void)
{
    /* BOM, CRLF, metadata with a trailing comment, columns shuffled, an unknown text column, blanks in fields. */
    static const char text[] = "\xEF\xBB\xBF# source: unit test\r\n"
                               "# rate_hz: 200   (nominal)\r\n"
                               "# frame: ENU\r\n"
                               "az, label ,gx, t\t,ay,gy,ax,gz\r\n"
                               "9.81,hello,0.1,0.000,0.2,-0.5,0.3, 1e-3\r\n"
                               " 9.80 ,world,0.2,0.005,0,-0.25,0.,2.5E-3\r\n";
    orient_trace tr;
    orient_trace_sample s;
    FILE *fp = mem_open(text, sizeof text - 1);
    CHECK(orient_trace_open_stream(&tr, fp, "odd.csv") == 0);
    CHECK_NEAR(tr.rate_hz, 200.0, 0.0);
    CHECK(!tr.has_mag_cols && !tr.has_truth_cols && !tr.has_moving_col);
    CHECK(orient_trace_next(&tr, &s) == 1);
    CHECK_NEAR(s.t, 0.0, 0.0);
    CHECK(s.has_gyr && s.has_acc && !s.has_mag && !s.has_truth && s.moving == -1);
    CHECK_NEAR(s.gyr.x, 0.1, 1e-7);
    CHECK_NEAR(s.gyr.y, -0.5, 1e-7);
    CHECK_NEAR(s.gyr.z, 1e-3, 1e-9);
    CHECK_NEAR(s.acc.x, 0.3, 1e-7);
    CHECK_NEAR(s.acc.y, 0.2, 1e-7);
    CHECK_NEAR(s.acc.z, 9.81, 1e-6);
    CHECK(orient_trace_next(&tr, &s) == 1);
    CHECK_NEAR(s.t, 0.005, 1e-15);
    CHECK_NEAR(s.acc.z, 9.80, 1e-6);
    CHECK_NEAR(s.gyr.z, 2.5e-3, 1e-9);
    CHECK(orient_trace_next(&tr, &s) == 0);
    CHECK(orient_trace_next(&tr, &s) == 0); /* end stays the end */
    CHECK(tr.nsamples == 2);
    CHECK(tr.line == 6);
    orient_trace_close(&tr);
    fclose(fp);
}

static void test_optional_columns(void)
{
    /* A magnetometer at a third of the gyro rate leaves empty fields; truth lost (nan) at one row; moving. */
    static const char text[] = "t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,moving\n"
                               "0.00,0,0,0,0,0,9.8,20,30,-40,1,0,0,0,0\n"
                               "0.01,0,0,0,0,0,9.8,,,,0.7071068,0.7071068,0,0,1\n"
                               "0.02,0,0,0,0,0,9.8, , ,  ,nan,NaN,nan,NAN,\n"
                               "0.03,nan,nan,nan,,,,21,31,-41,1,0,0,0,1"; /* no final newline */
    orient_trace tr;
    orient_trace_sample s;
    FILE *fp = mem_open(text, sizeof text - 1);
    CHECK(orient_trace_open_stream(&tr, fp, "opt.csv") == 0);
    CHECK(tr.has_mag_cols && tr.has_truth_cols && tr.has_moving_col);
    CHECK_NEAR(tr.rate_hz, 0.0, 0.0);
    CHECK(orient_trace_next(&tr, &s) == 1);
    CHECK(s.has_mag && s.has_truth && s.moving == 0);
    CHECK_NEAR(s.mag.x, 20.0, 0.0);
    CHECK_NEAR(s.mag.z, -40.0, 0.0);
    CHECK_NEAR(s.truth.w, 1.0, 0.0);
    CHECK(orient_trace_next(&tr, &s) == 1);
    CHECK(!s.has_mag && s.has_truth && s.moving == 1);
    CHECK_NEAR(s.truth.x, 0.7071068, 1e-7);
    CHECK(orient_trace_next(&tr, &s) == 1);
    CHECK(!s.has_mag && !s.has_truth && s.moving == -1 && s.has_gyr && s.has_acc);
    CHECK(orient_trace_next(&tr, &s) == 1);
    CHECK(!s.has_gyr && !s.has_acc && s.has_mag && s.has_truth && s.moving == 1);
    CHECK_NEAR(s.mag.y, 31.0, 0.0);
    CHECK_NEAR(s.t, 0.03, 1e-15);
    CHECK(orient_trace_next(&tr, &s) == 0);
    CHECK(tr.nsamples == 4);
    orient_trace_close(&tr);
    fclose(fp);
}

static void test_header_only_and_blank_tail(void)
{
    char msg[ORIENT_TRACE_ERROR_LEN];
    long n;
    static const char hdr_only[] = "# rate_hz: 100\n" HDR;
    static const char hdr_only_nonl[] = "t,gx,gy,gz,ax,ay,az";
    static const char blank_tail[] = HDR "0,0,0,0,0,0,9.8\n\n  \r\n\n";
    static const char jitter[] = HDR "0,0,0,0,0,0,9.8\n0.0049,0,0,0,0,0,9.8\n0.5,0,0,0,0,0,9.8\n"; /* a gap is fine */
    CHECK(read_all(hdr_only, sizeof hdr_only - 1, &n, msg, sizeof msg) == 0 && n == 0);
    CHECK(read_all(hdr_only_nonl, sizeof hdr_only_nonl - 1, &n, msg, sizeof msg) == 0 && n == 0);
    CHECK(read_all(blank_tail, sizeof blank_tail - 1, &n, msg, sizeof msg) == 0 && n == 1);
    CHECK(read_all(jitter, sizeof jitter - 1, &n, msg, sizeof msg) == 0 && n == 3);
    {
        /* Blank lines before the header are skipped; an empty header name is an ignored column. */
        static const char blank_hdr[] = "# a: b\n\n \nt,gx,gy,gz,,ax,ay,az,\n0,0,0,0,x,0,0,9.8,\n";
        CHECK_MSG(read_all(blank_hdr, sizeof blank_hdr - 1, &n, msg, sizeof msg) == 0 && n == 1, "%s", msg);
    }
}

static void test_malformed(void)
{
    EXPECT_ERROR("empty file", "", 1, 1, "no header row");
    EXPECT_ERROR("metadata only", "# source: x\n# rate_hz: 10\n", 1, 3, "no header row");
    EXPECT_ERROR("missing gz", "t,gx,gy,ax,ay,az\n0,0,0,0,0,9.8\n", 1, 1, "required column 'gz' is missing");
    EXPECT_ERROR("missing t", "gx,gy,gz,ax,ay,az\n", 1, 1, "required column 't' is missing");
    EXPECT_ERROR("header is data", "0,0,0,0,0,0,9.8\n", 1, 1, "required column 't' is missing");
    EXPECT_ERROR("partial mag", "t,gx,gy,gz,ax,ay,az,mx,mz\n", 1, 1, "column 'my' is missing");
    EXPECT_ERROR("partial truth", "# x\nt,gx,gy,gz,ax,ay,az,qw,qx,qy\n", 1, 2, "column 'qz' is missing");
    EXPECT_ERROR("duplicate", "t,gx,gy,gz,ax,ay,az,gx\n", 1, 1, "names column 'gx' twice");
    EXPECT_ERROR("bad rate", "# rate_hz: fast\n" HDR, 1, 1, "rate_hz: 'fast' is not a positive number");
    EXPECT_ERROR("negative rate", "# rate_hz: -5\n" HDR, 1, 1, "not a positive number");
    EXPECT_ERROR("rate with glued text", "# rate_hz: 100Hz\n" HDR, 1, 1, "not a positive number");
    EXPECT_ERROR("NED frame", "# frame: NED\n" HDR, 1, 1, "frame: 'NED' is not supported");
    EXPECT_ERROR("too few fields", HDR "0,0,0,0,0,0,9.8\n0.01,0,0,0,0,9.8\n", 0, 3, "row has 6 fields, the header has 7");
    EXPECT_ERROR("too many fields", HDR "0,0,0,0,0,0,9.8,1\n", 0, 2, "row has 8 fields, the header has 7");
    EXPECT_ERROR("text in gx", HDR "0,0,0,0,0,0,9.8\n0.01,abc,0,0,0,0,9.8\n", 0, 3, "column 'gx': 'abc' is not a number");
    EXPECT_ERROR("trailing text", HDR "0,0,0,0,0,0,9.8m/s2\n", 0, 2, "column 'az': '9.8m/s2' is not a number");
    EXPECT_ERROR("hex float", HDR "0,0x1p3,0,0,0,0,9.8\n", 0, 2, "column 'gx': '0x1p3' is not a number");
    EXPECT_ERROR("quoted names", "\"t\",\"gx\",\"gy\",\"gz\",\"ax\",\"ay\",\"az\"\n", 1, 1, "required column 't' is missing");
    EXPECT_ERROR("nan with payload", HDR "0,nan(1),0,0,0,0,9.8\n", 0, 2, "column 'gx': 'nan(1)' is not a number");
    EXPECT_ERROR("truth norm 1.005", "t,gx,gy,gz,ax,ay,az,qw,qx,qy,qz\n0,0,0,0,0,0,9.8,1.005,0,0,0\n", 0, 2,
                 "has norm 1.005, not 1");
    EXPECT_ERROR("two numbers", HDR "0,0,0,0,0,1 2,9.8\n", 0, 2, "column 'ay': '1 2' is not a number");
    EXPECT_ERROR("t repeats", HDR "0,0,0,0,0,0,9.8\n0,0,0,0,0,0,9.8\n", 0, 3, "is not after the previous row's t");
    EXPECT_ERROR("t goes back", HDR "1,0,0,0,0,0,9.8\n2,0,0,0,0,0,9.8\n1.5,0,0,0,0,0,9.8\n", 0, 4,
                 "t = 1.5 is not after the previous row's t = 2");
    EXPECT_ERROR("t empty", HDR ",0,0,0,0,0,9.8\n", 0, 2, "column 't' is empty or nan");
    EXPECT_ERROR("t nan", HDR "nan,0,0,0,0,0,9.8\n", 0, 2, "column 't' is empty or nan");
    EXPECT_ERROR("inf gyro", HDR "0,inf,0,0,0,0,9.8\n", 0, 2, "column 'gx': 'inf' is infinite");
    EXPECT_ERROR("-Infinity acc", HDR "0,0,0,0,-Infinity,0,9.8\n", 0, 2, "column 'ax': '-Infinity' is infinite");
    EXPECT_ERROR("inf t", HDR "inf,0,0,0,0,0,9.8\n", 0, 2, "column 't': 'inf' is infinite");
    EXPECT_ERROR("overflow", HDR "0,0,0,1e999,0,0,9.8\n", 0, 2, "column 'gz': '1e999' is out of range");
#if !ORIENT_DOUBLE
    EXPECT_ERROR("beyond float", HDR "0,0,0,0,0,0,1e39\n", 0, 2, "column 'az': '1e39' is out of range");
#endif
    EXPECT_ERROR("partial gyro row", HDR "0,0.1,,0.3,0,0,9.8\n", 0, 2, "column 'gy' is empty but 'gx' is not");
    EXPECT_ERROR("partial mag row", "t,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,9.8,,,5\n", 0, 2,
                 "column 'mx' is empty but 'mz' is not");
    EXPECT_ERROR("bad truth norm", "t,gx,gy,gz,ax,ay,az,qw,qx,qy,qz\n0,0,0,0,0,0,9.8,0.5,0,0,0\n", 0, 2,
                 "truth quaternion (qw,qx,qy,qz) has norm 0.5, not 1");
    EXPECT_ERROR("moving 2", "t,gx,gy,gz,ax,ay,az,moving\n0,0,0,0,0,0,9.8,2\n", 0, 2, "column 'moving': 2 is not 0 or 1");
    EXPECT_ERROR("blank inside data", HDR "0,0,0,0,0,0,9.8\n\n\n0.01,0,0,0,0,0,9.8\n", 0, 3, "blank line inside the data");
    EXPECT_ERROR("CR-only line ends", "t,gx,gy,gz,ax,ay,az\r0,0,0,0,0,0,9.8\r", 1, 1, "required column 'az' is missing");
    EXPECT_ERROR("control bytes in a field", HDR "0,\x1b[2J,0,0,0,0,9.8\n", 0, 2, "column 'gx': '?[2J' is not a number");
    EXPECT_ERROR("comment after header", HDR "0,0,0,0,0,0,9.8\n# late\n", 0, 3, "column 't': '# late' is not a number");
    {
        static const char nul[] = HDR "0,0,0\0,0,0,0,9.8\n";
        expect_error("NUL byte", nul, sizeof nul - 1, 0, 2, "NUL byte");
    }
    {
        /* An over-long data line (and one in the header), also when it is longer than the read block. */
        static char big[200000];
        size_t hl = strlen(HDR), i;
        memcpy(big, HDR, hl);
        for (i = hl; i < hl + ORIENT_TRACE_MAX_LINE + 1; i++) big[i] = ' ';
        big[i++] = '\n';
        expect_error("long line", big, i, 0, 2, "line is longer than 4096 bytes");
        for (i = hl; i < sizeof big; i++) big[i] = '0';
        expect_error("long line, no newline", big, sizeof big, 0, 2, "line is longer than 4096 bytes");
        for (i = 0; i < sizeof big; i++) big[i] = 'a';
        expect_error("long header", big, sizeof big, 1, 1, "line is longer than 4096 bytes");
    }
    {
        /* Exactly the limit is fine. */
        static char edge[ORIENT_TRACE_MAX_LINE + 64];
        char msg[ORIENT_TRACE_ERROR_LEN];
        long n;
        size_t hl = strlen(HDR), i;
        memcpy(edge, HDR, hl);
        memcpy(edge + hl, "0,0,0,0,0,0,9.8", 15);
        for (i = hl + 15; i < hl + ORIENT_TRACE_MAX_LINE; i++) edge[i] = ' ';
        edge[i++] = '\n';
        CHECK_MSG(read_all(edge, i, &n, msg, sizeof msg) == 0 && n == 1, "line at the limit: %s", msg);
    }
    {
        /* More columns than the reader holds. */
        char hdr[1024];
        size_t k = 0;
        int c;
        k += (size_t)snprintf(hdr + k, sizeof hdr - k, "t,gx,gy,gz,ax,ay,az");
        for (c = 0; c < ORIENT_TRACE_MAX_COLUMNS; c++) k += (size_t)snprintf(hdr + k, sizeof hdr - k, ",u%d", c);
        hdr[k++] = '\n';
        expect_error("too many columns", hdr, k, 1, 1, "more than 64 columns");
    }
}

static void test_sticky_error_and_files(void)
{
    static const char text[] = HDR "0,0,0,0,0,0,9.8\n0.01,x,0,0,0,0,9.8\n0.02,0,0,0,0,0,9.8\n";
    char path[] = "/tmp/orient_test_trace_XXXXXX";
    orient_trace tr;
    orient_trace_sample s;
    int fd = mkstemp(path);
    FILE *fp;
    CHECK(fd >= 0);
    if (fd < 0) return;
    fp = fdopen(fd, "wb");
    CHECK(fp != NULL);
    if (!fp) return;
    fwrite(text, 1, sizeof text - 1, fp);
    fclose(fp);
    CHECK(orient_trace_open(&tr, path) == 0);
    CHECK(orient_trace_next(&tr, &s) == 1);
    CHECK(orient_trace_next(&tr, &s) == -1);
    CHECK(strstr(orient_trace_error(&tr), ":3: column 'gx': 'x' is not a number") != NULL);
    CHECK(strncmp(orient_trace_error(&tr), path, strlen(path)) == 0);
    CHECK(orient_trace_next(&tr, &s) == -1); /* stays failed, same message */
    CHECK(strstr(orient_trace_error(&tr), ":3: ") != NULL);
    orient_trace_close(&tr);
    orient_trace_close(&tr); /* closing twice is harmless */
    remove(path);

    CHECK(orient_trace_open(&tr, "/tmp") == -1);
    CHECK(strstr(orient_trace_error(&tr), "/tmp:1: read error: ") != NULL); /* a directory opens, but cannot be read */
    orient_trace_close(&tr);

    CHECK(orient_trace_open(&tr, "/nonexistent/dir/trace.csv") == -1);
    CHECK(strstr(orient_trace_error(&tr), "/nonexistent/dir/trace.csv: cannot open: ") != NULL);
    orient_trace_close(&tr);
}

/* The reader's numbers are exactly strtod's: t (kept as double) over many formats, exponents and digit counts,
 * compared bit for bit. (The reader has a fast path for short decimals; this holds it to strtod.) */
typedef struct {
    double v;
    int idx;
} num_entry;

static int cmp_entry(const void *a, const void *b)
{
    double x = ((const num_entry *)a)->v, y = ((const num_entry *)b)->v;
    return (x > y) - (x < y);
}

static void test_numbers_match_strtod(void)
{
    enum { N = 20000 };
    static char text[N * 40 + 64], str[N][32];
    static num_entry e[N];
    static double want[N];
    static const char *const fmts[] = {"%.1g", "%.3g", "%.6g", "%.9g", "%.15g", "%.16g", "%.17g", "%.3e",
                                       "%.12e", "%.0f", "%.4f", "%.10f", "%.20f", "%.2e", "%+.5g", "%08.3f"};
    size_t len = 0;
    int i, n = 0, bad = 0, got = 0;
    unsigned long long r = 88172645463325252ull;
    orient_trace tr;
    orient_trace_sample smp;
    FILE *fp;
    for (i = 0; i < N; i++) {
        double mant;
        int ex;
        r ^= r << 13, r ^= r >> 7, r ^= r << 17;
        mant = (double)(r >> 11) / 9007199254740992.0;
        ex = (int)(r % 61u) - 30; /* 1e-30 .. 1e30 */
        snprintf(str[i], sizeof str[i], fmts[(r >> 7) % (sizeof fmts / sizeof fmts[0])], mant * pow(10.0, ex));
        e[i].v = strtod(str[i], NULL);
        e[i].idx = i;
    }
    /* t must increase: write the strings in order of their value, without repeats. */
    qsort(e, N, sizeof e[0], cmp_entry);
    len += (size_t)snprintf(text + len, sizeof text - len, "%s", HDR);
    for (i = 0; i < N; i++) {
        if (i > 0 && !(e[i].v > e[i - 1].v)) continue;
        len += (size_t)snprintf(text + len, sizeof text - len, "%s,0,0,0,0,0,9.8\n", str[e[i].idx]);
        want[n++] = e[i].v;
    }
    fp = mem_open(text, len);
    CHECK(orient_trace_open_stream(&tr, fp, "num.csv") == 0);
    while (orient_trace_next(&tr, &smp) == 1) {
        if (got < n && memcmp(&smp.t, &want[got], sizeof(double)) != 0 && bad++ < 5)
            fprintf(stderr, "row %d: reader %.17g, strtod %.17g\n", got + 2, smp.t, want[got]);
        got++;
    }
    CHECK_MSG(orient_trace_error(&tr)[0] == '\0', "%s", orient_trace_error(&tr));
    CHECK_MSG(got == n && n > N / 2, "read %d of %d rows", got, n);
    CHECK_MSG(bad == 0, "%d of %d values differ from strtod", bad, n);
    orient_trace_close(&tr);
    fclose(fp);
}

int main(void)
{
    test_odd_order_and_extras();
    test_optional_columns();
    test_header_only_and_blank_tail();
    test_malformed();
    test_sticky_error_and_files();
    test_numbers_match_strtod();
    return check_report("test_trace");
}
