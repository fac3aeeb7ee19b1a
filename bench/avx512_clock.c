/* Does running 512-bit instructions slow the scalar code between them?
 *
 * The renderer's camera packets measured faster on AVX2 than on AVX-512
 * inside whole renders (BENCHMARKS.md, "AVX-512 and the renderer's camera packets"). This probe times a
 * scalar integer loop (no vector instructions) run in chunks of 20,000
 * iterations, each chunk after a burst of 200 fused multiply-adds: none
 * (mode 0), 256-bit AVX2 (mode 1) or 512-bit AVX-512 (mode 2). Only the
 * scalar chunks are timed, so a slower mode 2 means the 512-bit bursts
 * slowed the code around them (a lower clock), not that they took time.
 *
 *   gcc -O2 bench/avx512_clock.c -o /tmp/avx512_clock
 *   for r in $(seq 12); do for m in 0 1 2; do taskset -c 1 /tmp/avx512_clock $m; done; done
 *
 * Needs a CPU with AVX-512F for mode 2. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

/* A dependent chain of integer multiplies, shifts and xors. */
static uint64_t scalar(uint64_t x, long n) {
    for (long i = 0; i < n; i++) {
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        x ^= x >> 13;
    }
    return x;
}

/* `n` dependent multiply-adds on `lanes` floats at once, compiled for
 * `isa` (GCC contracts `a * b + c` into one fused instruction). */
#define BURST(name, isa, lanes)                                          \
    __attribute__((target(isa))) static float name(float s, int n) {     \
        typedef float v __attribute__((vector_size(4 * (lanes))));       \
        v a = {0}, half = {0};                                           \
        for (int k = 0; k < (lanes); k++) a[k] = s, half[k] = 0.5f;      \
        for (int i = 0; i < n; i++) a = a * half + half;                 \
        return a[3];                                                     \
    }

BURST(burst256, "avx2,fma", 8)
BURST(burst512, "avx512f", 16)

int main(int argc, char **argv) {
    if (argc != 2 || argv[1][0] < '0' || argv[1][0] > '2') {
        fprintf(stderr, "usage: avx512_clock 0|1|2 (no bursts, AVX2 bursts, AVX-512 bursts)\n");
        return 2;
    }
    int mode = argv[1][0] - '0';
    const long chunk = 20000;
    const int chunks = 5000, burst = 200;
    uint64_t x = 1;
    float f = 1;
    double scalar_s = 0;
    for (int r = 0; r < chunks; r++) {
        if (mode == 1) f += burst256(f, burst);
        if (mode == 2) f += burst512(f, burst);
        double t = now();
        x = scalar(x, chunk);
        scalar_s += now() - t;
    }
    printf("mode %d: scalar loop %.3f ns per iteration (checksums %llu %g)\n", mode,
           scalar_s / ((double)chunks * chunk) * 1e9, (unsigned long long)x, f);
    return 0;
}
