/* SPDX-License-Identifier: MIT */
/*
 * serial.c - raw termios / stdio / pty output with a whole-frame ring buffer (see serial.h).
 */
#include "orient/linux/serial.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "orient/linux/clock.h"
#include "orient/error.h"
#include "orient/linux/access.h"

speed_t orient_serial_baud_constant(unsigned long baud)
{
    static const struct {
        unsigned long baud;
        speed_t c;
    } t[] = {
        {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
        {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
        {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
        {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
        {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000},
        {4000000, B4000000},
    };
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++) {
        if (t[i].baud == baud) return t[i].c;
    }
    return B0;
}

static void init(orient_serial *s)
{
    memset(s, 0, sizeof *s);
    s->rfd = s->wfd = s->slave_fd = -1;
    s->saved_flags = s->saved_rflags = -1;
}

/* Raw 8N1, no flow control, non-blocking reads (VMIN = 0, VTIME = 0). */
static int make_raw(orient_serial *s, int fd, speed_t speed, const char *what)
{
    struct termios t;
    if (tcgetattr(fd, &t) < 0) {
        snprintf(s->error, sizeof s->error, "%s: tcgetattr: %s", what, strerror(errno));
        return ORIENT_EIO;
    }
    cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~(tcflag_t)(CRTSCTS | CSTOPB | PARENB);
    t.c_iflag &= ~(tcflag_t)(IXON | IXOFF | IXANY);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (speed != B0 && (cfsetispeed(&t, speed) < 0 || cfsetospeed(&t, speed) < 0)) {
        snprintf(s->error, sizeof s->error, "%s: cfsetspeed: %s", what, strerror(errno));
        return ORIENT_EIO;
    }
    if (tcsetattr(fd, TCSANOW, &t) < 0) {
        snprintf(s->error, sizeof s->error, "%s: tcsetattr: %s", what, strerror(errno));
        return ORIENT_EIO;
    }
    return ORIENT_OK;
}

static int open_tty(orient_serial *s, const char *path, unsigned long baud)
{
    speed_t speed = orient_serial_baud_constant(baud);
    int fd;
    if (speed == B0) {
        snprintf(s->error, sizeof s->error, "serial %s: unsupported baud rate %lu", path, baud);
        return ORIENT_EINVAL;
    }
    fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        int err = errno;
        char hint[400];
        snprintf(s->error, sizeof s->error, "serial %s: open: %s; %s", path, strerror(err),
                 orient_access_hint(ORIENT_NODE_SERIAL, path, err, hint, sizeof hint));
        return ORIENT_EIO;
    }
    if (!isatty(fd)) {
        snprintf(s->error, sizeof s->error, "serial %s: not a terminal device", path);
        close(fd);
        return ORIENT_EINVAL;
    }
    if (tcgetattr(fd, &s->saved) < 0 || make_raw(s, fd, speed, path) != ORIENT_OK) {
        if (!s->error[0]) snprintf(s->error, sizeof s->error, "serial %s: tcgetattr: %s", path, strerror(errno));
        close(fd);
        return ORIENT_EIO;
    }
    s->restore_tty = true;
    s->rfd = s->wfd = fd;
    s->kind = ORIENT_PORT_TTY;
    return ORIENT_OK;
}

static int open_pty(orient_serial *s, const char *link)
{
    const char *name;
    int fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        snprintf(s->error, sizeof s->error, "pty: posix_openpt: %s", strerror(errno));
        return ORIENT_EIO;
    }
    if (grantpt(fd) < 0 || unlockpt(fd) < 0 || (name = ptsname(fd)) == NULL) {
        snprintf(s->error, sizeof s->error, "pty: grantpt/unlockpt/ptsname: %s", strerror(errno));
        close(fd);
        return ORIENT_EIO;
    }
    snprintf(s->slave_path, sizeof s->slave_path, "%s", name);
    /* Hold the slave open ourselves: without it the master reports a hang-up whenever no reader has the slave
     * open (poll would then spin), and a reader's close would lose the port's raw settings. */
    s->slave_fd = open(s->slave_path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (s->slave_fd < 0) {
        snprintf(s->error, sizeof s->error, "pty: open %s: %s", s->slave_path, strerror(errno));
        close(fd);
        return ORIENT_EIO;
    }
    /* Raw before any reader connects: no echo of commands, no CR/LF translation of the binary frames. */
    if (make_raw(s, s->slave_fd, B0, s->slave_path) != ORIENT_OK) {
        close(s->slave_fd);
        close(fd);
        return ORIENT_EIO;
    }
    s->rfd = s->wfd = fd;
    s->kind = ORIENT_PORT_PTY;
    if (link && link[0]) {
        struct stat st;
        /* Replace a stale link (its pty is gone: the orientd that made it has ended), never a regular file
         * someone else put there, nor a link to a pty that is still open: that is another orientd's port, and
         * taking it would cut its reader off (and its link would be deleted when we end). */
        if (lstat(link, &st) == 0) {
            char target[sizeof s->slave_path];
            struct stat ts;
            ssize_t n;
            if (!S_ISLNK(st.st_mode)) {
                snprintf(s->error, sizeof s->error, "pty: --pty-link %s exists and is not a symlink", link);
                close(s->slave_fd);
                close(fd);
                s->kind = ORIENT_PORT_CLOSED;
                return ORIENT_EINVAL;
            }
            n = readlink(link, target, sizeof target - 1);
            if (n > 0) target[n] = '\0';
            if (n > 0 && (size_t)n < sizeof target - 1 && stat(target, &ts) == 0 && S_ISCHR(ts.st_mode) &&
                strcmp(target, s->slave_path) != 0) {
                snprintf(s->error, sizeof s->error,
                         "pty: --pty-link %s already points at %s, a pty that is open (another orientd?): stop "
                         "that one, or choose another --pty-link (remove the link if nothing uses it)",
                         link, target);
                close(s->slave_fd);
                close(fd);
                s->kind = ORIENT_PORT_CLOSED;
                return ORIENT_ESTATE;
            }
            unlink(link);
        }
        if (symlink(s->slave_path, link) < 0) {
            snprintf(s->error, sizeof s->error, "pty: symlink %s -> %s: %s", link, s->slave_path, strerror(errno));
            close(s->slave_fd);
            close(fd);
            s->kind = ORIENT_PORT_CLOSED;
            return ORIENT_EIO;
        }
        snprintf(s->link_path, sizeof s->link_path, "%s", link);
    }
    return ORIENT_OK;
}

static int open_stdio(orient_serial *s)
{
    s->wfd = STDOUT_FILENO;
    s->rfd = STDIN_FILENO;
    /* Non-blocking writes on stdout (a pipe, file or terminal); the flags are restored at close, because the
     * open file description may be shared with the parent shell. */
    s->saved_flags = fcntl(s->wfd, F_GETFL);
    if (s->saved_flags < 0 || fcntl(s->wfd, F_SETFL, s->saved_flags | O_NONBLOCK) < 0) {
        snprintf(s->error, sizeof s->error, "stdout: fcntl: %s", strerror(errno));
        return ORIENT_EIO;
    }
    s->saved_rflags = fcntl(s->rfd, F_GETFL);
    if (s->saved_rflags >= 0) (void)fcntl(s->rfd, F_SETFL, s->saved_rflags | O_NONBLOCK);
    s->kind = ORIENT_PORT_STDIO;
    return ORIENT_OK;
}

int orient_serial_open(orient_serial *s, const char *port, unsigned long baud, const char *pty_link)
{
    init(s);
    if (!port || !port[0]) {
        snprintf(s->error, sizeof s->error, "serial: no port given");
        return ORIENT_EINVAL;
    }
    if (strcmp(port, "-") == 0) return open_stdio(s);
    if (strcmp(port, "pty") == 0) return open_pty(s, pty_link);
    return open_tty(s, port, baud);
}

size_t orient_serial_pending(const orient_serial *s)
{
    return s->count;
}

int orient_serial_flush(orient_serial *s)
{
    while (s->count > 0) {
        size_t first = ORIENT_SERIAL_RING - s->head;
        size_t n = s->count < first ? s->count : first;
        ssize_t w = write(s->wfd, s->ring + s->head, n);
        if (w < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) return ORIENT_OK;
            if (errno == EPIPE || errno == EIO) {
                /* The reader went away (a closed pipe; a tty whose other end hung up): drop what is queued. */
                s->peer_gone = true;
                s->count = 0;
                s->head = 0;
            }
            snprintf(s->error, sizeof s->error, "write: %s", strerror(errno));
            return ORIENT_EIO;
        }
        s->head = (s->head + (size_t)w) % ORIENT_SERIAL_RING;
        s->count -= (size_t)w;
        s->tx_bytes += (uint64_t)w;
        if ((size_t)w < n) return ORIENT_OK; /* the port is full for now */
    }
    s->head = 0; /* empty: restart at the front so that frames stay contiguous more often */
    return ORIENT_OK;
}

int orient_serial_send(orient_serial *s, const uint8_t *frame, size_t n)
{
    size_t tail, first;
    int rc;
    if (s->kind == ORIENT_PORT_CLOSED) return ORIENT_ESTATE;
    rc = orient_serial_flush(s);
    if (rc != ORIENT_OK && !s->peer_gone) return rc;
    if (n > ORIENT_SERIAL_RING - s->count) {
        s->tx_dropped_frames++;
        return ORIENT_EOVERFLOW;
    }
    tail = (s->head + s->count) % ORIENT_SERIAL_RING;
    first = ORIENT_SERIAL_RING - tail;
    if (n <= first) {
        memcpy(s->ring + tail, frame, n);
    } else {
        memcpy(s->ring + tail, frame, first);
        memcpy(s->ring, frame + first, n - first);
    }
    s->count += n;
    s->tx_frames++;
    rc = orient_serial_flush(s);
    return s->peer_gone ? ORIENT_OK : rc;
}

ssize_t orient_serial_read(orient_serial *s, uint8_t *buf, size_t cap)
{
    ssize_t r;
    if (s->rfd < 0) return -1;
    do {
        r = read(s->rfd, buf, cap);
    } while (r < 0 && errno == EINTR);
    if (r < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
        snprintf(s->error, sizeof s->error, "read: %s", strerror(errno));
        return -1;
    }
    if (r == 0 && s->kind != ORIENT_PORT_TTY) return -1; /* stdin at end of file */
    return r;
}

void orient_serial_close(orient_serial *s, int timeout_ms)
{
    uint64_t end = orient_clock_us() + (uint64_t)(timeout_ms > 0 ? timeout_ms : 0) * 1000u;
    if (s->kind == ORIENT_PORT_CLOSED) return;
    while (s->count > 0 && !s->peer_gone) {
        struct pollfd p = {s->wfd, POLLOUT, 0};
        uint64_t now = orient_clock_us();
        if (now >= end) break;
        if (poll(&p, 1, (int)((end - now) / 1000u) + 1) <= 0) continue;
        if (orient_serial_flush(s) != ORIENT_OK) break;
    }
    if (s->kind == ORIENT_PORT_TTY) {
        /* Let the UART send its buffer (bounded by the time already spent above), then restore the settings. */
        if (s->count == 0) (void)tcdrain(s->wfd);
        if (s->restore_tty) (void)tcsetattr(s->wfd, TCSANOW, &s->saved);
        close(s->wfd);
    } else if (s->kind == ORIENT_PORT_PTY) {
        /* Closing the master hangs the slave up and its reader loses what it has not read yet: wait (within the
         * time left) until the reader has taken the queued bytes, or has made no progress for 200 ms (none).
         * Bytes written to the master reach the slave's queue asynchronously (the tty flip-buffer work), so an
         * empty queue counts only once it has stayed empty for 50 ms. */
        int inq = 0, last = -1;
        uint64_t since = orient_clock_us();
        while (s->slave_fd >= 0 && ioctl(s->slave_fd, TIOCINQ, &inq) == 0) {
            uint64_t now = orient_clock_us();
            struct timespec ts = {0, 2000000};
            if (now >= end) break;
            if (inq != last) {
                last = inq;
                since = now;
            } else if (now - since > (inq == 0 ? 50000u : 200000u)) {
                break;
            }
            nanosleep(&ts, NULL);
        }
        if (s->link_path[0]) {
            char target[sizeof s->slave_path];
            ssize_t n = readlink(s->link_path, target, sizeof target - 1);
            /* Remove the link only if it still points at our slave. */
            if (n > 0 && (size_t)n < sizeof target) {
                target[n] = '\0';
                if (strcmp(target, s->slave_path) == 0) unlink(s->link_path);
            }
        }
        if (s->slave_fd >= 0) close(s->slave_fd);
        close(s->wfd);
    } else if (s->kind == ORIENT_PORT_STDIO) {
        if (s->saved_flags >= 0) (void)fcntl(s->wfd, F_SETFL, s->saved_flags);
        if (s->saved_rflags >= 0) (void)fcntl(s->rfd, F_SETFL, s->saved_rflags);
    }
    s->kind = ORIENT_PORT_CLOSED;
    s->rfd = s->wfd = s->slave_fd = -1;
}
