/*
 * plant.h: the plant and the replayed estimation errors of the C and C++
 * closed-loop examples (closed_loop.c, closed_loop.cpp). Nothing here uses
 * the library: the examples bring their own plant model, as a deployment
 * brings its own plant.
 *
 * The plant of the `paper-scaled-cost` scenario is a planar double
 * integrator, x = (px, py, vx, vy), u = (ax, ay), sampled with period T.
 * Paper eq. (2): the estimate of mode k arrives delta_k after the sampling
 * instant, so u_{k-1} still acts on [0, delta_k) and u_k on [delta_k, T):
 *
 *   x_{k+1} = A x_k + B1(delta_k) u_{k-1} + B2(delta_k) u_k,
 *
 * in closed form for this plant (s = T - delta):
 *   A  = [I, T I; 0, I],
 *   B1 = [(T^2 - s^2)/2 I; delta I],   B2 = [s^2/2 I; s I].
 *
 * The arithmetic is written out in a fixed order (compile with
 * -ffp-contract=off, so that no multiply-add is fused): the test of the
 * examples (crates/ffi/tests/c_example.rs) repeats it in Rust operation for
 * operation and compares the runs bit for bit.
 *
 * Replay files: one line per step, either
 *   ok   e0 e1 e2 e3    an estimate on time, x_hat = x + eps_k * e
 *   late e0 e1 e2 e3    the same estimate, delivered after 2 delta_k
 *   missing             no estimate
 * where e is a normalized error (|e_i| <= 1) scaled by the eps of the mode
 * in force. Blank lines and lines starting with '#' are skipped.
 */
#ifndef RMPC_EXAMPLE_PLANT_H
#define RMPC_EXAMPLE_PLANT_H

#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PLANT_NX 4
#define PLANT_NU 2

typedef struct Plant {
    double a[PLANT_NX][PLANT_NX];
    double b1[PLANT_NX][PLANT_NU];
    double b2[PLANT_NX][PLANT_NU];
} Plant;

/* The matrices of eq. (2) for period t and delay `delay`. */
static void plant_init(Plant *p, double t, double delay) {
    memset(p, 0, sizeof *p);
    for (int i = 0; i < PLANT_NX; i++) {
        p->a[i][i] = 1.0;
    }
    p->a[0][2] = t;
    p->a[1][3] = t;
    double s = t - delay;
    double pos1 = 0.5 * (t * t - s * s);
    double pos2 = 0.5 * s * s;
    for (int j = 0; j < PLANT_NU; j++) {
        p->b1[j][j] = pos1;
        p->b1[PLANT_NU + j][j] = delay;
        p->b2[j][j] = pos2;
        p->b2[PLANT_NU + j][j] = s;
    }
}

/* next = A x + B1 u_prev + B2 u, each entry summed left to right from 0. */
static void plant_step(const Plant *p, const double x[PLANT_NX], const double u_prev[PLANT_NU],
                       const double u[PLANT_NU], double next[PLANT_NX]) {
    for (int i = 0; i < PLANT_NX; i++) {
        double acc = 0.0;
        for (int j = 0; j < PLANT_NX; j++) {
            acc += p->a[i][j] * x[j];
        }
        for (int j = 0; j < PLANT_NU; j++) {
            acc += p->b1[i][j] * u_prev[j];
        }
        for (int j = 0; j < PLANT_NU; j++) {
            acc += p->b2[i][j] * u[j];
        }
        next[i] = acc;
    }
}

typedef enum ReplayKind { REPLAY_ON_TIME, REPLAY_LATE, REPLAY_MISSING } ReplayKind;

typedef struct ReplayStep {
    ReplayKind kind;
    double e[PLANT_NX];
} ReplayStep;

/* The next step of a replay file: 1 when read, 0 at the end, -1 on a
 * malformed line (reported on stderr with its number). */
static int replay_next(FILE *f, ReplayStep *out, int *line_no) {
    char line[512];
    while (fgets(line, sizeof line, f)) {
        ++*line_no;
        char *p = line;
        while (*p == ' ' || *p == '\t') {
            p++;
        }
        if (*p == '\0' || *p == '\n' || *p == '#') {
            continue;
        }
        if (strncmp(p, "missing", 7) == 0) {
            out->kind = REPLAY_MISSING;
            memset(out->e, 0, sizeof out->e);
            return 1;
        }
        if (strncmp(p, "ok ", 3) == 0) {
            out->kind = REPLAY_ON_TIME;
        } else if (strncmp(p, "late ", 5) == 0) {
            out->kind = REPLAY_LATE;
        } else {
            fprintf(stderr, "replay line %d: expected `ok`, `late` or `missing`\n", *line_no);
            return -1;
        }
        p = strchr(p, ' ');
        for (int i = 0; i < PLANT_NX; i++) {
            char *end = NULL;
            out->e[i] = strtod(p, &end);
            if (end == p) {
                fprintf(stderr, "replay line %d: expected %d numbers\n", *line_no, PLANT_NX);
                return -1;
            }
            p = end;
        }
        return 1;
    }
    return 0;
}

/* The IEEE-754 bits of a double, to print values exactly. */
static uint64_t bits_of(double v) {
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

/* One output line: k, the mode in force, the next mode, the status, the
 * estimate fault, the fallback flag, then u_k, x_k and the per-mode costs as
 * 16-hex-digit bit patterns. */
static void print_step(size_t k, uint32_t mode, uint32_t next, int status, int fault, int fallback,
                       const double u[PLANT_NU], const double x[PLANT_NX], const double *costs,
                       size_t n_modes) {
    printf("%zu %" PRIu32 " %" PRIu32 " %d %d %d", k, mode, next, status, fault, fallback);
    for (int i = 0; i < PLANT_NU; i++) {
        printf(" %016" PRIx64, bits_of(u[i]));
    }
    for (int i = 0; i < PLANT_NX; i++) {
        printf(" %016" PRIx64, bits_of(x[i]));
    }
    for (size_t i = 0; i < n_modes; i++) {
        printf(" %016" PRIx64, bits_of(costs[i]));
    }
    printf("\n");
}

#endif /* RMPC_EXAMPLE_PLANT_H */
