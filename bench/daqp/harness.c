/*
 * DAQP on the QPs of a closed loop of anytime-rmpc.
 *
 * Reads a file written by `export_qps export` (format in
 * crates/sim/examples/export_qps.rs), sets up one DAQP workspace per mode
 * pair (the pair's H and A, untimed, as a controller would offline) and
 * replays the QPs in the controller's order. Per QP it times, with
 * clock_gettime(CLOCK_MONOTONIC), the update of the linear term and the
 * bounds (daqp_update_ldp with DAQP_UPDATE_v | DAQP_UPDATE_d) and
 * daqp_solve. Between QPs of the same pair DAQP keeps its working set (its
 * ordinary warm start); where the controller seeds a pair with the working
 * set of another one (after a mode switch), the same rows are handed to
 * DAQP as active constraints (its `sense` flags, DAQP_UPDATE_sense).
 *
 * Each replay starts from fresh workspaces; a QP's time is the median of
 * its replays. Printed: median, 99th percentile and maximum over the QPs
 * of the steps and over all QPs, iterations, and the agreement of DAQP's
 * solutions with ours (the file's). `update_median_us` is the median of
 * daqp_update_ldp alone (its share of the QP's time).
 *
 * With --pair P only the QPs of the file's pair P (0-based) are replayed,
 * without the seeds of other pairs: one problem with its data in cache.
 *
 *   harness FILE [--reps R] [--primal-tol T] [--pair P]
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api.h"
#include "utils.h"

static FILE *in;
static const char *path;

static void die(const char *what) {
    fprintf(stderr, "harness: %s: %s\n", path, what);
    exit(1);
}

static void read_bytes(void *p, size_t n) {
    if (fread(p, 1, n, in) != n) die("truncated file");
}

static uint64_t read_u64(void) {
    uint8_t b[8];
    uint64_t v = 0;
    read_bytes(b, 8);
    for (int i = 7; i >= 0; i--) v = (v << 8) | b[i];
    return v;
}

static int64_t read_i64(void) { return (int64_t)read_u64(); }

static void read_f64s(double *p, size_t n) {
    for (size_t i = 0; i < n; i++) {
        uint64_t v = read_u64();
        memcpy(&p[i], &v, 8);
    }
}

static double *alloc_f64(size_t n) {
    double *p = malloc((n ? n : 1) * sizeof(double));
    if (!p) die("out of memory");
    return p;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Nearest-rank percentile of a sorted sample (as the Rust side). */
static double nearest_rank(const double *s, size_t len, int q) {
    if (len == 0) return NAN;
    size_t r = (len * (size_t)q + 99) / 100;
    if (r < 1) r = 1;
    return s[r - 1];
}

static double now_us(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e6 + (double)t.tv_nsec * 1e-3;
}

typedef struct {
    uint64_t kind, step, pair;
    int64_t seed, status;
    uint64_t iterations;
    double eps;
    double *f, *bupper, *x;
} Event;

static void report(const char *label, int horizon, long only, int reps, const Event *ev,
                   size_t ne, const double *per_qp, const double *per_qp_update, const int *iters,
                   int only_steps) {
    double *t = alloc_f64(ne), *u = alloc_f64(ne), *it = alloc_f64(ne);
    size_t k = 0;
    for (size_t i = 0; i < ne; i++) {
        if (ev[i].status == 2) continue; /* rejected before any QP */
        if (only_steps && ev[i].kind != 1) continue;
        t[k] = per_qp[i];
        u[k] = per_qp_update[i];
        it[k] = iters[i];
        k++;
    }
    qsort(t, k, sizeof(double), cmp_double);
    qsort(u, k, sizeof(double), cmp_double);
    qsort(it, k, sizeof(double), cmp_double);
    char pairs[32];
    if (only < 0) snprintf(pairs, sizeof pairs, "all");
    else snprintf(pairs, sizeof pairs, "%ld", only);
    printf("RESULT solver=daqp horizon=%d pairs=%s set=%s qps=%zu reps=%d median_us=%.3f p99_us=%.3f "
           "max_us=%.3f iter_median=%g iter_p99=%g iter_max=%g update_median_us=%.3f\n",
           horizon, pairs, label, k, reps, nearest_rank(t, k, 50), nearest_rank(t, k, 99),
           k ? t[k - 1] : NAN, nearest_rank(it, k, 50), nearest_rank(it, k, 99),
           k ? it[k - 1] : NAN, nearest_rank(u, k, 50));
    free(t);
    free(u);
    free(it);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: harness FILE [--reps R] [--primal-tol T] [--pair P]\n");
        return 2;
    }
    path = argv[1];
    int reps = 5;
    long only = -1;
    DAQPSettings settings;
    daqp_default_settings(&settings);
    for (int i = 2; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--reps")) reps = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--primal-tol")) settings.primal_tol = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--pair")) only = atol(argv[i + 1]);
        else {
            fprintf(stderr, "harness: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    if (reps < 1) reps = 1;

    in = fopen(path, "rb");
    if (!in) die("cannot open");
    char magic[8];
    read_bytes(magic, 8);
    if (memcmp(magic, "RMPCQP01", 8) != 0 || read_u64() != 1) die("not a QP file of version 1");
    size_t n = read_u64(), nz = read_u64();
    (void)read_u64(); /* nx */
    int horizon = (int)read_u64();
    size_t np = read_u64(), ne = read_u64();
    (void)read_u64(); /* steps */
    size_t nlen = read_u64();
    char name[256] = {0};
    if (nlen >= sizeof name) die("scenario name too long");
    read_bytes(name, nlen);

    double **H = malloc(np * sizeof *H), **A = malloc(np * sizeof *A), **bl = malloc(np * sizeof *bl);
    size_t *rows = malloc(np * sizeof *rows), mmax = 0, mmin = (size_t)-1;
    for (size_t p = 0; p < np; p++) {
        (void)read_u64();
        (void)read_u64();
        size_t m = rows[p] = read_u64();
        if (m > mmax) mmax = m;
        if (m < mmin) mmin = m;
        H[p] = alloc_f64(n * n);
        A[p] = alloc_f64(m * n);
        bl[p] = alloc_f64(m);
        read_f64s(H[p], n * n);
        read_f64s(A[p], m * n);
        read_f64s(bl[p], m);
        /* One-sided rows: DAQP's own infinity for -inf. */
        for (size_t i = 0; i < m; i++)
            if (!isfinite(bl[p][i])) bl[p][i] = bl[p][i] < 0 ? -DAQP_INF : DAQP_INF;
    }
    Event *ev = calloc(ne, sizeof *ev);
    double *z0 = alloc_f64(nz);
    for (size_t e = 0; e < ne; e++) {
        ev[e].kind = read_u64();
        ev[e].step = read_u64();
        ev[e].pair = read_u64();
        ev[e].seed = read_i64();
        ev[e].status = read_i64();
        ev[e].iterations = read_u64();
        if (ev[e].pair >= np || (ev[e].seed >= 0 && (size_t)ev[e].seed >= np)) die("bad pair index");
        size_t m = rows[ev[e].pair];
        read_f64s(&ev[e].eps, 1);
        read_f64s(z0, nz);
        ev[e].f = alloc_f64(n);
        ev[e].bupper = alloc_f64(m);
        ev[e].x = alloc_f64(n);
        read_f64s(ev[e].f, n);
        read_f64s(ev[e].bupper, m);
        read_f64s(ev[e].x, n);
    }
    fclose(in);
    if (only >= 0) {
        if ((size_t)only >= np) die("--pair out of range");
        size_t k = 0;
        for (size_t e = 0; e < ne; e++)
            if (ev[e].pair == (uint64_t)only) {
                ev[k] = ev[e];
                ev[k].seed = -1;
                k++;
            }
        ne = k;
    }
    fprintf(stderr, "%s: %s N = %d, n = %zu, m = %zu..%zu, %zu pairs, %zu QPs\n", path, name,
            horizon, n, mmin, mmax, np, ne);

    double *times = alloc_f64(ne * (size_t)reps), *utimes = alloc_f64(ne * (size_t)reps);
    int *iters = calloc(ne, sizeof *iters);
    int *flags = calloc(ne, sizeof *flags);
    double *x = alloc_f64(n), *zero_f = alloc_f64(n);
    memset(zero_f, 0, n * sizeof(double));
    double *open_up = alloc_f64(mmax);
    for (size_t i = 0; i < mmax; i++) open_up[i] = DAQP_INF;
    DAQPProblem *qp = calloc(np, sizeof *qp);
    DAQPWorkspace *work = calloc(np, sizeof *work);
    int **sense = malloc(np * sizeof *sense), **base = malloc(np * sizeof *base);
    for (size_t p = 0; p < np; p++) {
        sense[p] = calloc(rows[p], sizeof(int));
        base[p] = calloc(rows[p], sizeof(int));
    }
    double max_abs = 0, max_rel = 0;
    size_t compared = 0, mismatched = 0;
    DAQPResult res;
    memset(&res, 0, sizeof res);
    res.x = x;
    res.lam = NULL;

    for (int rep = 0; rep < reps; rep++) {
        /* Fresh workspaces: the set-up of every pair (offline, untimed). */
        for (size_t p = 0; p < np; p++) {
            if (only >= 0 && (long)p != only) continue;
            size_t m = rows[p];
            memset(&qp[p], 0, sizeof qp[p]);
            qp[p].n = (int)n;
            qp[p].m = (int)m;
            qp[p].ms = 0;
            qp[p].H = H[p];
            qp[p].f = zero_f;
            qp[p].A = A[p];
            qp[p].bupper = open_up; /* replaced by every QP's own before its solve */
            qp[p].blower = bl[p];
            memset(sense[p], 0, m * sizeof(int));
            qp[p].sense = sense[p];
            memset(&work[p], 0, sizeof work[p]);
            work[p].settings = &settings;
            if (setup_daqp(&qp[p], &work[p], NULL) < 0) die("daqp set-up failed");
            /* Rows DAQP ignores (zero rows) stay ignored when seeding. */
            for (size_t i = 0; i < m; i++) base[p][i] = work[p].sense[i] & DAQP_IMMUTABLE;
        }
        for (size_t e = 0; e < ne; e++) {
            const Event *E = &ev[e];
            DAQPWorkspace *w = &work[E->pair];
            DAQPProblem *q = &qp[E->pair];
            int mask = DAQP_UPDATE_v | DAQP_UPDATE_d;
            q->f = E->f;
            q->bupper = E->bupper;
            if (E->seed >= 0 && work[E->seed].n_active > 0) {
                const DAQPWorkspace *src = &work[E->seed];
                int *s = sense[E->pair];
                memcpy(s, base[E->pair], rows[E->pair] * sizeof(int));
                for (int j = 0; j < src->n_active; j++) s[src->WS[j]] |= DAQP_ACTIVE;
                mask |= DAQP_UPDATE_sense;
            }
            if (E->status == 2) {
                /* Rejected before the QP: the controller loads the seed and
                 * solves nothing. */
                if (mask & DAQP_UPDATE_sense) daqp_update_ldp(mask, w, q);
                times[e * reps + rep] = utimes[e * reps + rep] = 0;
                continue;
            }
            double t0 = now_us();
            int err = daqp_update_ldp(mask, w, q);
            double tu = now_us();
            if (err >= 0) daqp_solve(&res, w);
            else res.exitflag = err;
            double t1 = now_us();
            times[e * reps + rep] = t1 - t0;
            utimes[e * reps + rep] = tu - t0;
            if (rep == 0) {
                iters[e] = res.iter;
                flags[e] = res.exitflag;
                int daqp_solved = res.exitflag == DAQP_EXIT_OPTIMAL || res.exitflag == DAQP_EXIT_SOFT_OPTIMAL;
                if (daqp_solved != (E->status == 0)) mismatched++;
                if (daqp_solved && E->status == 0) {
                    double d = 0, scale = 1;
                    for (size_t i = 0; i < n; i++) {
                        double di = fabs(x[i] - E->x[i]);
                        if (di > d) d = di;
                        if (fabs(E->x[i]) > scale) scale = fabs(E->x[i]);
                    }
                    if (d > max_abs) max_abs = d;
                    if (d / scale > max_rel) max_rel = d / scale;
                    compared++;
                }
            }
        }
        for (size_t p = 0; p < np; p++) {
            if (only >= 0 && (long)p != only) continue;
            work[p].settings = NULL; /* ours, not DAQP's to free */
            free_daqp_workspace(&work[p]);
            free_daqp_ldp(&work[p]);
        }
    }
    /* A QP's time (and that of its update alone): the median of its replays. */
    double *per_qp = alloc_f64(ne), *per_qp_update = alloc_f64(ne);
    double *t = alloc_f64((size_t)reps);
    for (size_t e = 0; e < ne; e++) {
        memcpy(t, &times[e * reps], (size_t)reps * sizeof(double));
        qsort(t, (size_t)reps, sizeof(double), cmp_double);
        per_qp[e] = t[reps / 2];
        memcpy(t, &utimes[e * reps], (size_t)reps * sizeof(double));
        qsort(t, (size_t)reps, sizeof(double), cmp_double);
        per_qp_update[e] = t[reps / 2];
    }
    report("step", horizon, only, reps, ev, ne, per_qp, per_qp_update, iters, 1);
    report("all", horizon, only, reps, ev, ne, per_qp, per_qp_update, iters, 0);
    size_t nonoptimal = 0;
    for (size_t e = 0; e < ne; e++)
        if (ev[e].status != 2 && flags[e] != DAQP_EXIT_OPTIMAL) nonoptimal++;
    printf("AGREE solver=daqp horizon=%d primal_tol=%g compared=%zu max_abs_dx=%.3e max_rel_dx=%.3e "
           "status_mismatch=%zu not_optimal=%zu\n",
           horizon, settings.primal_tol, compared, max_abs, max_rel, mismatched, nonoptimal);
    return 0;
}
