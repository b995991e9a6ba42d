/* SPDX-License-Identifier: MIT */
/*
 * access.h - what to do when a device node does not open: the advice orientd appends to an open() error on
 * /dev/i2c-*, /dev/gpiochip* and serial ports (/dev/tty*, /dev/serial/by-id/..., /dev/orient-board), so that
 * "Permission denied" or "No such file or directory" comes with the group to join (the node's own group, read
 * from the node), the udev rule to install (firmware/linux/60-orientd.rules, docs/BOARD.md), or the driver to load.
 */
#ifndef ORIENT_LINUX_ACCESS_H
#define ORIENT_LINUX_ACCESS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { ORIENT_NODE_I2C = 0, ORIENT_NODE_GPIO, ORIENT_NODE_SERIAL } orient_node_kind;

/* Advice for an open of path (a node of that kind) that failed with errno err, written to buf (size n, always
 * NUL-terminated): one sentence without a trailing period, or "" where there is nothing to add. Returns buf. */
char *orient_access_hint(orient_node_kind kind, const char *path, int err, char *buf, size_t n);

#ifdef __cplusplus
}
#endif

#endif
