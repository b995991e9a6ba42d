/* SPDX-License-Identifier: MIT */
/*
 * tests/mcu/compare_runs.c - compares two trace_9d outputs (host and MCU) row by row (host-only helper of
 * scripts/cross.sh m4f). Same header, same number of rows, the same t text on every row, the same flags on
 * every row, and every quaternion pair within TOL radians of each other (angle of a^-1 b, in double).
 *
 *   compare_runs A.csv B.csv TOL     prints the rows, the largest angle and how many rows differ at all;
 *                                    exit 0 if all hold, 1 if not (the first differences are named), 2 usage/IO.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int parse(const char *line, char *t, size_t tcap, double q[4], unsigned long *flags)
{
    const char *c = strchr(line, ',');
    char *end;
    int i;
    if (!c || (size_t)(c - line) >= tcap) return -1;
    memcpy(t, line, (size_t)(c - line));
    t[c - line] = '\0';
    for (i = 0; i < 4; i++) {
        q[i] = strtod(c + 1, &end);
        if (end == c + 1 || *end != ',') return -1;
        c = end;
    }
    *flags = strtoul(c + 1, &end, 10);
    if (end == c + 1 || (*end != '\n' && *end != '\0')) return -1;
    return 0;
}

int main(int argc, char **argv)
{
    FILE *fa, *fb;
    char la[512], lb[512], ta[64], tb[64];
    double tol, worst = 0.0;
    long row = 1, rows = 0, differ = 0, bad = 0, worst_row = 0;
    if (argc != 4 || (tol = atof(argv[3])) <= 0) {
        fprintf(stderr, "usage: compare_runs A.csv B.csv TOL_RAD\n");
        return 2;
    }
    fa = fopen(argv[1], "r");
    fb = fopen(argv[2], "r");
    if (!fa || !fb) {
        fprintf(stderr, "compare_runs: cannot read %s\n", !fa ? argv[1] : argv[2]);
        return 2;
    }
    if (!fgets(la, sizeof la, fa) || !fgets(lb, sizeof lb, fb) || strcmp(la, lb) != 0) {
        fprintf(stderr, "compare_runs: the headers differ (or a file is empty)\n");
        return 1;
    }
    for (;;) {
        char *ra = fgets(la, sizeof la, fa), *rb = fgets(lb, sizeof lb, fb);
        double qa[4], qb[4], dot, cross, ang;
        unsigned long fla, flb;
        row++;
        if (!ra || !rb) {
            if (ra || rb) {
                fprintf(stderr, "compare_runs: %s ends at line %ld, the other goes on\n", !ra ? argv[1] : argv[2],
                        row - 1);
                return 1;
            }
            break;
        }
        rows++;
        if (parse(la, ta, sizeof ta, qa, &fla) || parse(lb, tb, sizeof tb, qb, &flb)) {
            fprintf(stderr, "compare_runs: line %ld is malformed\n", row);
            return 1;
        }
        if (strcmp(ta, tb) != 0 || fla != flb) {
            if (bad < 5) fprintf(stderr, "compare_runs: line %ld: t %s / %s, flags %lu / %lu\n", row, ta, tb, fla, flb);
            bad++;
        }
        if (strcmp(la, lb) != 0) differ++;
        /* angle of a* (x) b: 2 atan2(|vector part|, |scalar part|), accurate near 0 */
        dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
        {
            double x = qa[0] * qb[1] - qa[1] * qb[0] - qa[2] * qb[3] + qa[3] * qb[2];
            double y = qa[0] * qb[2] + qa[1] * qb[3] - qa[2] * qb[0] - qa[3] * qb[1];
            double z = qa[0] * qb[3] - qa[1] * qb[2] + qa[2] * qb[1] - qa[3] * qb[0];
            cross = sqrt(x * x + y * y + z * z);
        }
        ang = 2.0 * atan2(cross, fabs(dot));
        if (!(ang <= worst)) {
            worst = ang;
            worst_row = row;
        }
    }
    printf("compare_runs: %ld rows; %ld differ in any digit; largest angle %.3g rad (%.1f float eps, line %ld), "
           "limit %.3g; rows with other t or flags: %ld\n",
           rows, differ, worst, worst / 1.1920929e-07, worst_row, tol, bad);
    if (rows == 0 || bad > 0 || !(worst <= tol)) {
        fprintf(stderr, "compare_runs: %s and %s disagree\n", argv[1], argv[2]);
        return 1;
    }
    return 0;
}
