/* SPDX-License-Identifier: MIT */
/*
 * notify.h - the systemd notification protocol (sd_notify(3)) without libsystemd: a datagram to $NOTIFY_SOCKET.
 * orientd sends READY=1 once streaming starts, WATCHDOG=1 from its main loop (every half of $WATCHDOG_USEC, only
 * while samples keep arriving) and STOPPING=1 at shutdown. Without $NOTIFY_SOCKET every call does nothing.
 */
#ifndef ORIENT_LINUX_NOTIFY_H
#define ORIENT_LINUX_NOTIFY_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    bool enabled;          /* $NOTIFY_SOCKET is set */
    uint64_t watchdog_us;  /* $WATCHDOG_USEC (for this pid), 0: no watchdog */
    uint64_t next_ping_us;
} orient_notify;

void orient_notify_init(orient_notify *n);
/* Send a state string ("READY=1", "STOPPING=1", ...). Returns 0, or -1 (errno) when the send failed. */
int orient_notify_send(const orient_notify *n, const char *state);
/* WATCHDOG=1 when half the watchdog period has passed since the last ping; now_us is CLOCK_MONOTONIC. */
void orient_notify_watchdog(orient_notify *n, uint64_t now_us);

#ifdef __cplusplus
}
#endif

#endif
