/* SPDX-License-Identifier: MIT */
/*
 * serial.h - the output port of orientd: a serial tty in raw mode (termios), stdout/stdin ("-"), or a
 * pseudo-terminal it creates ("pty"), with non-blocking writes through a ring buffer that holds only whole frames.
 *
 * orient_serial_send enqueues a frame whole or not at all: when the ring has no room (the link is slower than the
 * output), the frame is dropped and counted in tx_dropped_frames, so the receiver never sees a truncated frame
 * except, at worst, the one frame being written when the program is killed. Bytes leave the ring as fast as the
 * port takes them (orient_serial_flush, called from the main loop when poll() says the port is writable).
 */
#ifndef ORIENT_LINUX_SERIAL_H
#define ORIENT_LINUX_SERIAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>
#include <termios.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ORIENT_SERIAL_RING (16u * 1024u) /* ~170 ms at 921600 baud: bounded latency when the link saturates */

typedef enum { ORIENT_PORT_CLOSED = 0, ORIENT_PORT_TTY, ORIENT_PORT_STDIO, ORIENT_PORT_PTY } orient_port_kind;

typedef struct {
    orient_port_kind kind;
    int rfd, wfd;           /* read side (commands) and write side (frames); the same fd except for stdio */
    int slave_fd;           /* pty: our own open slave, so readers can come and go without hang-ups */
    bool restore_tty;
    struct termios saved;   /* tty settings to restore at close */
    int saved_flags;        /* stdio: fd flags of stdout to restore */
    int saved_rflags;
    char slave_path[128];   /* pty: the path readers open */
    char link_path[256];    /* pty: symlink made to slave_path, removed at close */
    uint8_t ring[ORIENT_SERIAL_RING];
    size_t head, count;     /* ring: oldest byte at head, count bytes queued */
    uint64_t tx_frames, tx_bytes, tx_dropped_frames;
    bool peer_gone;         /* stdio: stdout closed by the reader (EPIPE) */
    char error[512];
} orient_serial;

/* Baud rate to its termios constant (B0 when unsupported). Supported: the standard rates 1200 ... 4000000,
 * including 460800, 500000, 576000, 921600, 1000000, 1152000, 1500000, 2000000, 2500000, 3000000, 3500000. */
speed_t orient_serial_baud_constant(unsigned long baud);

/* Open port: a tty device path, "-" (frames to stdout, commands from stdin) or "pty" (creates a pseudo-terminal;
 * pty_link, if not NULL, becomes a symlink to its slave). Returns ORIENT_OK or ORIENT_EIO/EINVAL with s->error set. */
int orient_serial_open(orient_serial *s, const char *port, unsigned long baud, const char *pty_link);

/* Enqueue one whole frame (or drop it: ORIENT_EOVERFLOW, counted) and write what the port takes now. */
int orient_serial_send(orient_serial *s, const uint8_t *frame, size_t n);

/* Write queued bytes without blocking. Returns ORIENT_OK or ORIENT_EIO (s->error) on a real write error. */
int orient_serial_flush(orient_serial *s);

/* Bytes still queued. */
size_t orient_serial_pending(const orient_serial *s);

/* Read whatever command bytes are available without blocking: returns the count (0 none), or -1 on error/EOF. */
ssize_t orient_serial_read(orient_serial *s, uint8_t *buf, size_t cap);

/* Flush what can be flushed within timeout_ms, restore the tty / fd flags, close, remove the pty link. */
void orient_serial_close(orient_serial *s, int timeout_ms);

#ifdef __cplusplus
}
#endif

#endif
