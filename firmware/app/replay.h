/* SPDX-License-Identifier: MIT */
/*
 * replay.h - `orientd --replay TRACE|- [--mode gyro|6d|9d] ...` (CONVENTIONS.md, "Replay contract").
 * Implemented in replay.c by the estimator engineer; orientd.c's main dispatches to it.
 */
#ifndef ORIENT_REPLAY_H
#define ORIENT_REPLAY_H

/* argv[0] is the program name; the arguments include "--replay". Returns the process exit code. */
int orientd_replay_main(int argc, char **argv);

#endif
