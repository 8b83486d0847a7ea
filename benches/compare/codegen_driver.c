/* Timing driver of the generated C controller (`cargo xtask bench-compare`, task `codegen_c_*`).
 *
 * Built by examples/bench_compare.rs as `cc -std=c99 -O2 codegen_driver.c -lm` next to `gen.c`,
 * the C file of `brunovsky_control::generate` (the library function `brunovsky codegen --lang c`
 * prints) for `FlexibleJoint::default()`, output x2, gains (-24, -50, -35, -10), prefix `fj`. It times one call of the
 * generated `fj_u` and of the closed form written by hand below (the same formula as `HandFlexJoint::u`
 * in benches/compare/fixture.rs), each over the same 1024 seeded states (SplitMix64, seed 7, the
 * states of `fixture::seeded_states(1024, 7)`), checks that the two agree to 1e-9 (1 + |u|), and
 * prints one JSON line per variant: {"task", "seconds" (median per call), "repeats", "samples",
 * "iters_per_sample"}.
 *
 * Usage: driver [--quick] [--profile gen|hand N] (--profile: no timing, N passes over the
 * states of one variant, for callgrind).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gen.c"

#define NSTATES 1024

static double states[NSTATES][4];

static uint64_t splitmix_state;
static uint64_t splitmix_next(void) {
    uint64_t z;
    splitmix_state += 0x9E3779B97F4A7C15ULL;
    z = splitmix_state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}
static double uniform(double lo, double hi) {
    return lo + (hi - lo) * ((double)(splitmix_next() >> 11) / (double)(1ULL << 53));
}

/* u = alpha + beta k^T T written out by hand (fixture.rs's HandFlexJoint::u). */
static const double J1 = 1.0, J2 = 1.0, F1 = 0.5, F2 = 0.5, KS = 10.0, NG = 2.0, MGD = 1.0 * 9.81 * 0.5;
static const double GAIN[4] = {-24.0, -50.0, -35.0, -10.0};
static inline double hand_u(const double *x) {
    double x1 = x[0], x2 = x[1], x3 = x[2], x4 = x[3];
    double sn = sin(x2), c = cos(x2);
    double s = x2 - x1 / NG;
    double f3 = (-F1 * x3 - KS / NG * s) / J1;
    double f4 = (-F2 * x4 - KS * s - MGD * c) / J2;
    double z4 = KS / (J2 * NG) * x3 + (MGD * sn - KS) / J2 * x4 - F2 / J2 * f4;
    double da1 = -F2 / J2 * KS / (J2 * NG);
    double da2 = MGD * c / J2 * x4 - F2 / J2 * (MGD * sn - KS) / J2;
    double da3 = KS / (J2 * NG);
    double da4 = (MGD * sn - KS) / J2 + F2 * F2 / (J2 * J2);
    double lf4 = da1 * x3 + da2 * x4 + da3 * f3 + da4 * f4;
    double beta = J1 * J2 * NG / KS;
    return -lf4 * beta + beta * (GAIN[0] * x2 + GAIN[1] * x4 + GAIN[2] * f4 + GAIN[3] * z4);
}

static volatile double sink;

static double pass_gen(void) {
    double acc = 0.0, u[1];
    for (int i = 0; i < NSTATES; i++) {
        fj_u(states[i], u);
        acc += u[0];
    }
    return acc;
}
static double pass_hand(void) {
    double acc = 0.0;
    for (int i = 0; i < NSTATES; i++) acc += hand_u(states[i]);
    return acc;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Passes per sample so that one sample lasts at least `min_sample` seconds. */
static long calibrate(double (*pass)(void), double min_sample) {
    long iters = 1;
    sink = pass(); /* warm-up */
    for (;;) {
        double t = now();
        for (long k = 0; k < iters; k++) sink = pass();
        double e = now() - t;
        if (e >= min_sample || iters >= (1L << 28)) return iters;
        long grow = e > 0.0 ? (long)ceil(min_sample / e * 1.2) : 16;
        if (grow < 2) grow = 2;
        if (grow > 16) grow = 16;
        iters *= grow;
    }
}

/* Per-call seconds of one sample of `iters` passes. */
static double sample(double (*pass)(void), long iters) {
    double t = now();
    for (long k = 0; k < iters; k++) sink = pass();
    return (now() - t) / (double)iters / NSTATES;
}

static void emit(const char *task, const double *samples, int reps, long iters) {
    double sorted[16];
    memcpy(sorted, samples, sizeof(double) * (size_t)reps);
    qsort(sorted, (size_t)reps, sizeof(double), cmp);
    double med = reps % 2 ? sorted[reps / 2] : 0.5 * (sorted[reps / 2 - 1] + sorted[reps / 2]);
    printf("{\"task\": \"%s\", \"seconds\": %.6e, \"repeats\": %d, \"samples\": [", task, med, reps);
    for (int r = 0; r < reps; r++) printf("%s%.6e", r ? ", " : "", samples[r]);
    printf("], \"iters_per_sample\": %ld, \"compiler\": \"cc -std=c99 -O2\"}\n", iters * NSTATES);
}

int main(int argc, char **argv) {
    int quick = 0;
    splitmix_state = 7;
    for (int i = 0; i < NSTATES; i++) {
        states[i][0] = 0.52359877559829887307710723054658381 + uniform(-0.5, 0.5);
        states[i][1] = 1.04719755119659774615421446109316763 + uniform(-0.5, 0.5);
        states[i][2] = 1.0 + uniform(-1.0, 1.0);
        states[i][3] = 2.0 + uniform(-1.0, 1.0);
    }
    for (int i = 0; i < NSTATES; i++) {
        double u[1], h = hand_u(states[i]);
        fj_u(states[i], u);
        if (!(fabs(u[0] - h) <= 1e-9 * (1.0 + fabs(h)))) {
            fprintf(stderr, "codegen_driver.c: state %d: generated u = %.17g, hand u = %.17g\n", i, u[0], h);
            return 1;
        }
    }
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) quick = 1;
        if (!strcmp(argv[i], "--profile") && i + 2 < argc) {
            long n = atol(argv[i + 2]);
            double (*pass)(void) = strcmp(argv[i + 1], "gen") ? pass_hand : pass_gen;
            for (long k = 0; k < n; k++) sink = pass();
            return 0;
        }
    }
    double min_sample = quick ? 0.02 : 0.05;
    int reps = quick ? 3 : 9;
    long it_gen = calibrate(pass_gen, min_sample), it_hand = calibrate(pass_hand, min_sample);
    double s_gen[16], s_hand[16];
    /* alternating samples, so that a change of load hits both variants alike */
    for (int r = 0; r < reps; r++) {
        s_gen[r] = sample(pass_gen, it_gen);
        s_hand[r] = sample(pass_hand, it_hand);
    }
    emit("codegen_c_u_call", s_gen, reps, it_gen);
    emit("codegen_c_hand_call", s_hand, reps, it_hand);
    return 0;
}
