/* SPDX-License-Identifier: MIT */
/*
 * notify.c - sd_notify(3) datagrams (see notify.h). The socket path may start with '@' (abstract namespace).
 */
#include "orient/linux/notify.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

void orient_notify_init(orient_notify *n)
{
    const char *sock = getenv("NOTIFY_SOCKET");
    const char *wd = getenv("WATCHDOG_USEC");
    const char *wpid = getenv("WATCHDOG_PID");
    memset(n, 0, sizeof *n);
    n->enabled = sock && sock[0];
    if (n->enabled && wd && (!wpid || strtol(wpid, NULL, 10) == (long)getpid())) {
        n->watchdog_us = strtoull(wd, NULL, 10);
    }
}

int orient_notify_send(const orient_notify *n, const char *state)
{
    const char *sock = getenv("NOTIFY_SOCKET");
    struct sockaddr_un addr;
    size_t len;
    socklen_t alen;
    ssize_t r;
    int fd;
    if (!n->enabled || !sock) return 0;
    len = strlen(sock);
    if (len == 0 || len >= sizeof addr.sun_path || (sock[0] != '/' && sock[0] != '@')) return -1;
    memset(&addr, 0, sizeof addr);
    addr.sun_family = AF_UNIX;
    memcpy(addr.sun_path, sock, len);
    if (sock[0] == '@') addr.sun_path[0] = '\0';
    alen = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + len);
    fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return -1;
    /* Never block the sensor loop on a slow receiver: a notification that does not fit is dropped. */
    r = sendto(fd, state, strlen(state), MSG_NOSIGNAL | MSG_DONTWAIT, (const struct sockaddr *)&addr, alen);
    close(fd);
    return r < 0 ? -1 : 0;
}

void orient_notify_watchdog(orient_notify *n, uint64_t now_us)
{
    if (!n->watchdog_us || now_us < n->next_ping_us) return;
    n->next_ping_us = now_us + n->watchdog_us / 2;
    (void)orient_notify_send(n, "WATCHDOG=1");
}
