/* What does memory the process has not touched yet cost, and what does
 * giving it back cost?
 *
 * World::build spent about 40 % of its one-thread time in the kernel,
 * faulting in pages the build allocated fresh (BENCHMARKS.md, "The world
 * build's fresh memory"). This probe maps MB megabytes, asks for ordinary
 * (HUGE 0) or transparent huge pages (HUGE 1), writes one byte per 4 KiB
 * page from THREADS threads (each its own contiguous part), then unmaps it,
 * and prints the time per megabyte of the writes and the time of munmap.
 *
 *   gcc -O2 -pthread bench/fresh_pages.c -o /tmp/fresh_pages
 *   for r in 1 2 3; do for h in 0 1; do for t in 1 2; do /tmp/fresh_pages 200 $t $h; done; done; done
 *
 * Linux only (madvise). */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <time.h>

static char *memory;
static size_t bytes;
static long threads;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static void *touch(void *arg) {
    long part = (long)arg;
    size_t size = bytes / threads;
    for (size_t o = part * size; o < (part + 1) * size; o += 4096)
        memory[o] = 1;
    return NULL;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s MB THREADS HUGE\n", argv[0]);
        return 2;
    }
    long mb = atol(argv[1]);
    threads = atol(argv[2]);
    int huge = atoi(argv[3]);
    if (mb <= 0 || threads <= 0 || threads > 64) {
        fprintf(stderr, "MB and THREADS (at most 64) must be positive\n");
        return 2;
    }
    bytes = (size_t)mb << 20;
    memory = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (memory == MAP_FAILED) {
        perror("mmap");
        return 1;
    }
    madvise(memory, bytes, huge ? MADV_HUGEPAGE : MADV_NOHUGEPAGE);
    pthread_t pool[64];
    double t0 = now();
    for (long i = 0; i < threads; i++)
        pthread_create(&pool[i], NULL, touch, (void *)i);
    for (long i = 0; i < threads; i++)
        pthread_join(pool[i], NULL);
    double touched = now() - t0;
    t0 = now();
    munmap(memory, bytes);
    double unmapped = now() - t0;
    printf("%ld MB, %ld threads, huge pages %s: %.1f ms to touch (%.2f ms/MB), munmap %.2f ms\n",
           mb, threads, huge ? "asked" : "off", touched * 1e3, touched * 1e3 / mb, unmapped * 1e3);
    return 0;
}
