/* SPDX-License-Identifier: MIT */
/*
 * demo.h - `orientd --demo`: prints computed output showing the rotation core at work.
 * Implemented in demo.c by the C core engineer; orientd.c's main dispatches to it.
 */
#ifndef ORIENT_DEMO_H
#define ORIENT_DEMO_H

/* argv[0] is the program name; the arguments include "--demo". Returns the process exit code. */
int orientd_demo_main(int argc, char **argv);

#endif
