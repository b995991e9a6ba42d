/* SPDX-License-Identifier: MIT */
/* calib.c - mounting and calibration (see calib.h). */
#include "orient/calib.h"

#include <math.h>
#include <stdlib.h>
#include "orient/mat3.h"
#include "orient/quat.h"
#include "orient/vec3.h"

const char *const orient_mount_names[ORIENT_MOUNT_COUNT] = {
    "+x+y+z", "+x-y-z", "-x+y-z", "-x-y+z", "+x+z-y", "+x-z+y", "-x+z+y", "-x-z-y",
    "+y+x-z", "+y-x+z", "-y+x+z", "-y-x-z", "+y+z+x", "+y-z-x", "-y+z-x", "-y-z+x",
    "+z+x+y", "+z-x-y", "-z+x-y", "-z-x+y", "+z+y-x", "+z-y+x", "-z+y+x", "-z-y-x",
};

orient_calib orient_calib_identity(void) {
    orient_calib c;
    orient_mat3 i = orient_mat3_identity();
    orient_vec3 z = {0, 0, 0};
    c.gyr.offset = c.acc.offset = c.mag.offset = z;
    c.gyr.m = c.acc.m = c.mag.m = i;
    c.mag_align = i;
    c.mount = i;
    return c;
}

int orient_mount_from_name(const char *name, orient_mat3 *r) {
    if (!name || !r) return ORIENT_EINVAL;
    size_t len = 0;
    while (len < 7 && name[len] != '\0') len++; /* never reads past the terminator */
    if (len != 6) return ORIENT_EINVAL;
    orient_mat3 m;
    bool used[3] = {false, false, false};
    for (int row = 0; row < 3; row++) {
        char s = name[2 * row], a = name[2 * row + 1];
        if ((s != '+' && s != '-') || a < 'x' || a > 'z') return ORIENT_EINVAL;
        int col = a - 'x';
        if (used[col]) return ORIENT_EINVAL;
        used[col] = true;
        for (int k = 0; k < 3; k++) m.m[row][k] = 0;
        m.m[row][col] = s == '+' ? 1 : -1;
    }
    if (orient_mat3_det(m) < 0) return ORIENT_EINVAL; /* a mirror image is no mounting */
    *r = m;
    return ORIENT_OK;
}

int orient_mount_from_quat(orient_quat q, orient_mat3 *r) {
    if (!r) return ORIENT_EINVAL;
    if (!isfinite(q.w) || !isfinite(q.x) || !isfinite(q.y) || !isfinite(q.z)) return ORIENT_EINVAL;
    if (orient_quat_norm(q) < ORIENT_R(1e-6)) return ORIENT_EINVAL;
    *r = orient_mat3_from_quat(orient_quat_normalize(q));
    return ORIENT_OK;
}

int orient_mount_parse(const char *text, orient_mat3 *r) {
    if (!text || !r) return ORIENT_EINVAL;
    if (text[0] == '+' || text[0] == '-') {
        /* a name starts with a sign and an axis letter; "-0.5,..." is a number */
        if (text[1] >= 'x' && text[1] <= 'z') return orient_mount_from_name(text, r);
    }
    double v[4];
    const char *p = text;
    for (int i = 0; i < 4; i++) {
        char *end = NULL;
        v[i] = strtod(p, &end);
        if (end == p) return ORIENT_EINVAL;
        p = end;
        while (*p == ' ') p++;
        if (i < 3) {
            if (*p != ',') return ORIENT_EINVAL;
            p++;
        }
    }
    if (*p != '\0') return ORIENT_EINVAL;
    orient_quat q = {(orient_real)v[0], (orient_real)v[1], (orient_real)v[2], (orient_real)v[3]};
    return orient_mount_from_quat(q, r);
}

int orient_mount_name(orient_mat3 r, char name[7]) {
    for (int row = 0; row < 3; row++) {
        int col = -1;
        for (int k = 0; k < 3; k++) {
            orient_real a = orient_fabs(r.m[row][k]);
            if (orient_fabs(a - 1) <= ORIENT_R(1e-3)) {
                if (col >= 0) return ORIENT_ENOTSUP;
                col = k;
            } else if (a > ORIENT_R(1e-3)) {
                return ORIENT_ENOTSUP;
            }
        }
        if (col < 0) return ORIENT_ENOTSUP;
        name[2 * row] = r.m[row][col] > 0 ? '+' : '-';
        name[2 * row + 1] = (char)('x' + col);
    }
    name[6] = '\0';
    orient_mat3 check;
    return orient_mount_from_name(name, &check) == ORIENT_OK ? ORIENT_OK : ORIENT_ENOTSUP;
}

orient_vec3 orient_calib3_apply(const orient_calib3 *c, orient_vec3 v) {
    return orient_mat3_mul_vec(c->m, orient_vec3_sub(v, c->offset));
}

orient_imu_sample orient_calib_apply(const orient_calib *c, orient_imu_sample s) {
    s.gyr = orient_mat3_mul_vec(c->mount, orient_calib3_apply(&c->gyr, s.gyr));
    s.acc = orient_mat3_mul_vec(c->mount, orient_calib3_apply(&c->acc, s.acc));
    if (s.has_mag) {
        orient_vec3 m = orient_mat3_mul_vec(c->mag_align, orient_calib3_apply(&c->mag, s.mag));
        s.mag = orient_mat3_mul_vec(c->mount, m);
    }
    return s;
}
