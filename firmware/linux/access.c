/* SPDX-License-Identifier: MIT */
/*
 * access.c - advice for device nodes that do not open (see access.h).
 */
#include "orient/linux/access.h"

#include <dirent.h>
#include <errno.h>
#include <grp.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The other nodes of /dev whose names start with prefix ("i2c-", "gpiochip"), space-separated, or "" if none. */
static void list_nodes(const char *prefix, char *out, size_t n)
{
    DIR *dir = opendir("/dev");
    size_t used = 0, plen = strlen(prefix);
    int count = 0;
    struct dirent *e;
    out[0] = '\0';
    if (!dir) return;
    while ((e = readdir(dir)) != NULL && count < 8) {
        int w;
        if (strncmp(e->d_name, prefix, plen) != 0) continue;
        w = snprintf(out + used, n - used, "%s/dev/%s", count ? " " : "", e->d_name);
        if (w < 0 || (size_t)w >= n - used) break;
        used += (size_t)w;
        count++;
    }
    closedir(dir);
}

/* "group NAME" of the node (its gid where the name is unknown), and its permission bits. */
static int node_group(const char *path, char *grp, size_t n, unsigned *mode)
{
    struct stat st;
    struct group *g;
    if (stat(path, &st) != 0) return -1;
    g = getgrgid(st.st_gid);
    if (g) snprintf(grp, n, "%s", g->gr_name);
    else snprintf(grp, n, "%u", (unsigned)st.st_gid);
    *mode = (unsigned)(st.st_mode & 07777);
    return 0;
}

static char *denied(orient_node_kind kind, const char *path, char *buf, size_t n)
{
    static const char *const usual[3] = {"i2c", "gpio", "dialout"};
    char grp[64];
    unsigned mode = 0;
    if (node_group(path, grp, sizeof grp, &mode) == 0 && strcmp(grp, "root") != 0 && (mode & 0060)) {
        snprintf(buf, n,
                 "%s belongs to group %s (mode %04o): add the user that runs orientd to it (sudo usermod -aG %s "
                 "USER, then log in again; orientd.service's user gets it from orientd.sysusers.conf, "
                 "docs/BOARD.md)",
                 path, grp, mode, grp);
    } else if (kind == ORIENT_NODE_SERIAL) {
        snprintf(buf, n,
                 "%s is for root only here: give it to group dialout (a udev rule, as 60-orientd.rules does for a "
                 "USB board) and add the user to dialout, or run as root (docs/BOARD.md)",
                 path);
    } else {
        snprintf(buf, n,
                 "%s is for root only here (no %s group gives access): install firmware/linux/60-orientd.rules "
                 "(udev: group %s, mode 0660) and add the user to group %s (sudo usermod -aG %s USER; "
                 "orientd.sysusers.conf creates the group), or run as root (docs/BOARD.md)",
                 path, usual[kind], usual[kind], usual[kind], usual[kind]);
    }
    return buf;
}

char *orient_access_hint(orient_node_kind kind, const char *path, int err, char *buf, size_t n)
{
    char others[160];
    if (!buf || n == 0) return buf;
    buf[0] = '\0';
    if (!path) return buf;
    if (err == EACCES || err == EPERM) return denied(kind, path, buf, n);
    if (err == ENOENT || err == ENODEV || err == ENXIO) {
        switch (kind) {
        case ORIENT_NODE_I2C:
            list_nodes("i2c-", others, sizeof others);
            snprintf(buf, n,
                     "no such I2C bus: enable I2C (Raspberry Pi: sudo raspi-config nonint do_i2c 0, or "
                     "dtparam=i2c_arm=on in config.txt and reboot) and load the i2c-dev driver (sudo modprobe "
                     "i2c-dev; echo i2c-dev | sudo tee /etc/modules-load.d/i2c-dev.conf keeps it); %s%s",
                     others[0] ? "buses present: " : "no /dev/i2c-* exists now", others);
            break;
        case ORIENT_NODE_GPIO:
            list_nodes("gpiochip", others, sizeof others);
            snprintf(buf, n, "no such GPIO chip (gpiodetect lists them); %s%s",
                     others[0] ? "chips present: " : "no /dev/gpiochip* exists", others);
            break;
        case ORIENT_NODE_SERIAL:
            snprintf(buf, n,
                     "no such port: is the board plugged in? (ls /dev/serial/by-id/; with 60-orientd.rules a "
                     "known USB board is /dev/orient-board; a Raspberry Pi UART needs enable_uart=1)");
            break;
        }
        return buf;
    }
    if (err == EBUSY) {
        if (kind == ORIENT_NODE_SERIAL)
            snprintf(buf, n,
                     "another program has the port open (fuser -v %s shows which; ModemManager probes new USB "
                     "serial ports unless udev sets ID_MM_DEVICE_IGNORE, as 60-orientd.rules does; a serial "
                     "console on the UART must be disabled)",
                     path);
        else if (kind == ORIENT_NODE_GPIO)
            snprintf(buf, n, "the line is in use by another program (gpioinfo shows its consumer)");
        else
            snprintf(buf, n, "the bus is busy (another program, or a kernel driver bound to the device)");
    }
    return buf;
}
