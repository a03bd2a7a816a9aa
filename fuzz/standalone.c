/* standalone.c - a main() for the fuzz targets without libFuzzer: replays files and
 * directories of inputs, then (with -random N [-seed S]) N pseudo-random inputs of up to
 * 1024 bytes. Built with gcc and -fsanitize=address,undefined by fuzz/Makefile (target
 * "san") for tests/test_sanitizers.py, and without sanitizers for valgrind.
 *
 *   build/san_eval_double [-random N] [-seed S] [FILE|DIR]...
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static long run_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    uint8_t *buf;
    long n;
    if (f == NULL) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (uint8_t *)malloc(n > 0 ? (size_t)n : 1);
    if (buf == NULL || (n > 0 && fread(buf, 1, (size_t)n, f) != (size_t)n)) {
        fprintf(stderr, "cannot read %s\n", path);
        exit(2);
    }
    fclose(f);
    LLVMFuzzerTestOneInput(buf, (size_t)n);
    free(buf);
    return 1;
}

static long run_path(const char *path)
{
    struct stat st;
    long count = 0;
    if (stat(path, &st) != 0) {
        fprintf(stderr, "no such file: %s\n", path);
        exit(2);
    }
    if (S_ISDIR(st.st_mode)) {
        DIR *d = opendir(path);
        struct dirent *e;
        if (d == NULL) {
            exit(2);
        }
        while ((e = readdir(d)) != NULL) {
            char sub[4096];
            if (e->d_name[0] == '.') {
                continue;
            }
            snprintf(sub, sizeof sub, "%s/%s", path, e->d_name);
            count += run_path(sub);
        }
        closedir(d);
        return count;
    }
    return run_file(path);
}

static uint64_t next(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

int main(int argc, char **argv)
{
    long random_inputs = 0, files = 0, i;
    uint64_t seed = 1;
    int a;
    static uint8_t buf[1024];
    for (a = 1; a < argc; ++a) {
        if (strcmp(argv[a], "-random") == 0 && a + 1 < argc) {
            random_inputs = atol(argv[++a]);
        } else if (strcmp(argv[a], "-seed") == 0 && a + 1 < argc) {
            seed = strtoull(argv[++a], NULL, 10);
        } else {
            files += run_path(argv[a]);
        }
    }
    for (i = 0; i < random_inputs; ++i) {
        const size_t n = (size_t)(next(&seed) % sizeof buf);
        size_t k;
        for (k = 0; k < n; ++k) {
            buf[k] = (uint8_t)next(&seed);
        }
        LLVMFuzzerTestOneInput(buf, n);
    }
    printf("ran %ld file(s) and %ld random input(s)\n", files, random_inputs);
    return 0;
}
