/*
 * orientd - the Orient board program (see README.md and docs/PROTOCOL.md).
 *
 *   orientd --replay TRACE ...   run the estimator over a trace (replay.c, CONVENTIONS.md "Replay contract")
 *   orientd --demo               show the rotation core at work (demo.c)
 *   orientd --imu PART ...       own an IMU and stream orientation frames (streaming: being written)
 */
#include <stdio.h>
#include <string.h>

#include "demo.h"
#include "replay.h"

/* Weak references: replay.c and demo.c are written by other engineers at the same time; until a part lands,
 * orientd still builds and says plainly that the mode is absent from this build. */
#pragma weak orientd_replay_main
#pragma weak orientd_demo_main

static int has_flag(int argc, char **argv, const char *flag)
{
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], flag) == 0) return 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (has_flag(argc, argv, "--replay")) {
        if (!orientd_replay_main) {
            fprintf(stderr, "orientd: --replay is not part of this build (firmware/app/replay.c missing)\n");
            return 2;
        }
        return orientd_replay_main(argc, argv);
    }
    if (has_flag(argc, argv, "--demo")) {
        if (!orientd_demo_main) {
            fprintf(stderr, "orientd: --demo is not part of this build (firmware/app/demo.c missing)\n");
            return 2;
        }
        return orientd_demo_main(argc, argv);
    }
    fprintf(stderr, "orientd: streaming (--imu) is not part of this build yet\n");
    return 2;
}
