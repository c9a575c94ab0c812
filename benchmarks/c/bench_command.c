/* Times homovis_command (the guarded eq. 9) over many calls; prints ns per call. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "homovis_controller.h"

int main(int argc, char **argv)
{
    const long calls = argc > 1 ? atol(argv[1]) : 10000000L;
    const int rigid = argc > 2 ? atoi(argv[2]) : 0;
    const homovis_gains gains = {1.0, 0.2, 600.0, -0.69, 15.0, 1e-3};
    struct timespec begin, end;
    double v, omega, sink = 0.0;
    long i;
    clock_gettime(CLOCK_MONOTONIC, &begin);
    for (i = 0; i < calls; ++i) {
        const double wiggle = 1e-9 * (double)(i & 1023);
        homovis_command(&gains, rigid, 120.0 + wiggle, 1.1, 0.1, 0.8, 0.02, &v, &omega);
        sink += v + omega;
    }
    clock_gettime(CLOCK_MONOTONIC, &end);
    printf("%.3f %g\n", ((end.tv_sec - begin.tv_sec) * 1e9 + (end.tv_nsec - begin.tv_nsec)) / calls, sink);
    return 0;
}
