/* SPDX-License-Identifier: MIT */
/*
 * test_fuzz_corpus.c - every input under tests/fuzz/corpus/<target>/ through that target's libFuzzer harness
 * (tests/fuzz/fuzz_<target>.c), without libFuzzer: the seeds, and any input a fuzzing run found to crash (saved
 * there as a regression input), are replayed on every CTest run, plain and under ASan/UBSan, with the same property
 * checks the fuzzer uses. A violated property aborts; the input's path is printed just before it runs.
 */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

/* Each harness defines LLVMFuzzerTestOneInput; give each its own name here. */
#define LLVMFuzzerTestOneInput fuzz_trace_one
#include "../fuzz/fuzz_trace.c"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_frame_one
#include "../fuzz/fuzz_frame.c"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_command_one
#include "../fuzz/fuzz_command.c"
#undef LLVMFuzzerTestOneInput

static int replay_dir(const char *target, int (*one)(const uint8_t *, size_t))
{
    char dir[512];
    DIR *d;
    struct dirent *ent;
    int files = 0;
    snprintf(dir, sizeof dir, "%s/tests/fuzz/corpus/%s", ORIENT_SOURCE_DIR, target);
    d = opendir(dir);
    CHECK_MSG(d != NULL, "cannot open %s", dir);
    if (!d) return 0;
    while ((ent = readdir(d)) != NULL) {
        static uint8_t data[1 << 16];
        char path[1024];
        size_t len;
        FILE *fp;
        if (ent->d_name[0] == '.') continue;
        snprintf(path, sizeof path, "%s/%s", dir, ent->d_name);
        fp = fopen(path, "rb");
        CHECK_MSG(fp != NULL, "cannot open %s", path);
        if (!fp) continue;
        len = fread(data, 1, sizeof data, fp);
        fclose(fp);
        printf("%s\n", path);
        fflush(stdout);
        (void)one(data, len);
        files++;
    }
    closedir(d);
    CHECK_MSG(files > 0, "no inputs in %s", dir);
    return files;
}

int main(void)
{
    int n = replay_dir("trace", fuzz_trace_one);
    n += replay_dir("frame", fuzz_frame_one);
    n += replay_dir("command", fuzz_command_one);
    printf("replayed %d corpus inputs\n", n);
    return check_report("test_fuzz_corpus");
}
