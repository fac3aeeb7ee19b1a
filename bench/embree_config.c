/* Appends $EMBREE_EXTRA_CONFIG to the configuration string every
 * rtcNewDevice call gets, so that a peer program can be run with another
 * Embree configuration without changing it (Embree 3 reads no configuration
 * file or environment variable of its own). bench/rays.py --embree-config
 * builds and preloads it; by hand:
 *
 *   gcc -O2 -shared -fPIC bench/embree_config.c -o /tmp/embree_config.so -ldl
 *   EMBREE_EXTRA_CONFIG=isa=avx2,verbose=1 LD_PRELOAD=/tmp/embree_config.so \
 *       /tmp/embree3_rays MESH.ply 1920 1080 1 1 0 0 2.5 0 0 0 0 1 0 25
 *
 * (verbose=1 makes Embree print the ISA it runs with.)
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *RTCDevice;

RTCDevice rtcNewDevice(const char *config) {
    RTCDevice (*real)(const char *) = (RTCDevice(*)(const char *))dlsym(RTLD_NEXT, "rtcNewDevice");
    const char *extra = getenv("EMBREE_EXTRA_CONFIG");
    if (!extra || !*extra) return real(config);
    static char joined[4096];
    int n = snprintf(joined, sizeof joined, "%s%s%s", config ? config : "", config && *config ? "," : "", extra);
    if (n < 0 || n >= (int)sizeof joined) {
        fprintf(stderr, "embree_config: configuration too long\n");
        exit(2);
    }
    return real(joined);
}
