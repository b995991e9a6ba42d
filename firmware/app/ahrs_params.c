/* SPDX-License-Identifier: MIT */
/*
 * ahrs_params.c - estimator settings by name (see ahrs_params.h).
 */
#include "ahrs_params.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { P_REAL, P_BOOL } ptype;

typedef struct {
    const char *name;
    ptype type;
    size_t off;
    double lo, hi; /* accepted range, inclusive */
} param;

#define R_(f, lo, hi) {#f, P_REAL, offsetof(orient_ahrs_settings, f), lo, hi}

/* Every tunable field except the integrator (--integrator) and latency (--latency), which have their own flags.
 * Ranges only keep values physically meaningful (time constants >= 0, thresholds >= 0); 0 disables where the
 * settings header says so. */
static const param params[] = {
    R_(tau_acc, 0, 1e6), R_(tau_scale, 0, 1e6), R_(tau_hi, 0, 1e6),
    {"mag_delay_comp", P_BOOL, offsetof(orient_ahrs_settings, mag_delay_comp), 0, 1},
    R_(gyr_max, 1e-3, 1e6), R_(gyr_noise, 0, 10), R_(bias_sigma_init, 0, 10), R_(bias_sigma_motion, 1e-9, 10),
    R_(scale_clip, 0, 1), R_(cross_clip, 0, 1), R_(acc_dir_noise, 0, 10), R_(mag_noise, 0, 10),
    R_(mag_floor, 0, 10), R_(mag_corr_t, 0, 1e6),
};

int orientd_ahrs_param_set(orient_ahrs_settings *s, const char *assignment, char *err, size_t errlen)
{
    const char *eq = strchr(assignment, '=');
    if (!eq || eq == assignment) {
        snprintf(err, errlen, "--set needs NAME=VALUE, got '%.60s'", assignment);
        return -1;
    }
    size_t n = (size_t)(eq - assignment);
    const param *p = NULL;
    for (size_t i = 0; i < sizeof params / sizeof params[0]; i++) {
        if (strlen(params[i].name) == n && strncmp(params[i].name, assignment, n) == 0) {
            p = &params[i];
            break;
        }
    }
    if (!p) {
        snprintf(err, errlen, "--set: unknown estimator setting '%.*s' (known: %s)", (int)(n > 60 ? 60 : n),
                 assignment, orientd_ahrs_param_names());
        return -1;
    }
    const char *v = eq + 1;
    char *end = NULL;
    errno = 0;
    double x = strtod(v, &end);
    if (p->type == P_BOOL && (!strcmp(v, "true") || !strcmp(v, "false"))) {
        x = !strcmp(v, "true");
    } else if (errno || end == v || *end != '\0' || !isfinite(x)) {
        snprintf(err, errlen, "--set %s: '%.40s' is not a number", p->name, v);
        return -1;
    }
    if (!(x >= p->lo && x <= p->hi) || (p->type == P_BOOL && x != floor(x))) {
        snprintf(err, errlen, "--set %s: %.40s is outside [%g, %g]%s", p->name, v, p->lo, p->hi,
                 p->type == P_BOOL ? " or not a whole number" : "");
        return -1;
    }
    char *base = (char *)s + p->off;
    switch (p->type) {
    case P_REAL: *(orient_real *)(void *)base = (orient_real)x; break;
    case P_BOOL: *(bool *)(void *)base = x != 0; break;
    }
    return 0;
}

const char *orientd_ahrs_param_names(void)
{
    static char names[1024];
    if (!names[0]) {
        size_t used = 0;
        for (size_t i = 0; i < sizeof params / sizeof params[0] && used + 32 < sizeof names; i++) {
            used += (size_t)snprintf(names + used, sizeof names - used, "%s%s", i ? " " : "", params[i].name);
        }
    }
    return names;
}
