/* SPDX-License-Identifier: MIT */
/*
 * vecfile.h - reader of the shared test-vector files (tests/vectors/rotation.txt; format in that file's
 * header and in tests/vectors/gen_rotation.py): '#' comment lines, blank lines, and one case per line
 *     OP TAG : IN... : OUT...
 * with whitespace-separated decimal numbers. Header-only, for the C tests.
 *
 *   vecfile vf;
 *   if (vecfile_open(&vf, path) != 0) { puts(vf.err); ... }
 *   while ((rc = vecfile_next(&vf)) == 1) { vf.op, vf.tag, vf.in[0..nin), vf.out[0..nout), vf.line }
 *   rc == -1: vf.err says what is wrong and where (path:line); rc == 0: end of file.
 *   vecfile_close(&vf);
 */
#ifndef ORIENT_TEST_VECFILE_H
#define ORIENT_TEST_VECFILE_H

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define VECFILE_MAX_NUMS 32
#define VECFILE_LINE_MAX 4096

typedef struct {
    FILE *fp;
    char path[512];
    long line;
    char op[64], tag[64];
    double in[VECFILE_MAX_NUMS], out[VECFILE_MAX_NUMS];
    int nin, nout;
    char err[1024];
} vecfile;

static inline int vecfile_open(vecfile *v, const char *path)
{
    memset(v, 0, sizeof *v);
    snprintf(v->path, sizeof v->path, "%s", path);
    v->fp = fopen(path, "r");
    if (!v->fp) {
        snprintf(v->err, sizeof v->err, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

/* Parse whitespace-separated numbers from *p up to the next ':' or end of string. */
static inline int vecfile_numbers_(vecfile *v, char **p, double *dst, int *n, const char *what)
{
    char *s = *p;
    *n = 0;
    for (;;) {
        char *end;
        double x;
        while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
        if (*s == '\0' || *s == ':') break;
        if (*n >= VECFILE_MAX_NUMS) {
            snprintf(v->err, sizeof v->err, "%s:%ld: more than %d %s numbers", v->path, v->line,
                     VECFILE_MAX_NUMS, what);
            return -1;
        }
        errno = 0;
        x = strtod(s, &end);
        if (end == s || (*end && !strchr(" \t\r\n:", *end)) || errno == ERANGE) {
            snprintf(v->err, sizeof v->err, "%s:%ld: bad %s number near \"%.20s\"", v->path, v->line, what, s);
            return -1;
        }
        dst[(*n)++] = x;
        s = end;
    }
    *p = s;
    return 0;
}

static inline int vecfile_next(vecfile *v)
{
    char buf[VECFILE_LINE_MAX];
    for (;;) {
        char *p, *q;
        size_t len;
        if (!fgets(buf, sizeof buf, v->fp)) {
            if (ferror(v->fp)) {
                snprintf(v->err, sizeof v->err, "%s:%ld: read error", v->path, v->line + 1);
                return -1;
            }
            return 0;
        }
        v->line++;
        len = strlen(buf);
        if (len == sizeof buf - 1 && buf[len - 1] != '\n' && !feof(v->fp)) {
            snprintf(v->err, sizeof v->err, "%s:%ld: line longer than %d characters", v->path, v->line,
                     VECFILE_LINE_MAX - 2);
            return -1;
        }
        p = buf;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '\n' || *p == '\r' || *p == '\0') continue;
        /* OP and TAG: two words before the first ':'. */
        q = strchr(p, ':');
        if (!q) {
            snprintf(v->err, sizeof v->err, "%s:%ld: expected 'OP TAG : IN : OUT'", v->path, v->line);
            return -1;
        }
        *q = '\0';
        v->op[0] = v->tag[0] = '\0';
        {
            char extra[8] = "";
            int k = sscanf(p, "%63s %63s %7s", v->op, v->tag, extra);
            if (k != 2) {
                snprintf(v->err, sizeof v->err, "%s:%ld: expected exactly OP and TAG before ':'", v->path, v->line);
                return -1;
            }
        }
        p = q + 1;
        if (vecfile_numbers_(v, &p, v->in, &v->nin, "input") != 0) return -1;
        if (*p != ':') {
            snprintf(v->err, sizeof v->err, "%s:%ld: missing ':' before the outputs", v->path, v->line);
            return -1;
        }
        p++;
        if (vecfile_numbers_(v, &p, v->out, &v->nout, "output") != 0) return -1;
        if (*p == ':') {
            snprintf(v->err, sizeof v->err, "%s:%ld: more than two ':' separators", v->path, v->line);
            return -1;
        }
        return 1;
    }
}

static inline void vecfile_close(vecfile *v)
{
    if (v->fp) fclose(v->fp);
    v->fp = NULL;
}

#endif
