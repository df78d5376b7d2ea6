/*
 * closed_loop.c: the closed loop of the `paper-scaled-cost` scenario in C,
 * on the tables that `rmpc build` writes, through the C ABI of
 * anytime-rmpc (anytime_rmpc.h).
 *
 *   closed_loop TABLES REPLAY [--fixed-mode M] [--alpha A] [--expect FINGERPRINT]
 *
 * TABLES is the tables file (`rmpc build -s paper-scaled-cost -o TABLES`),
 * REPLAY the estimation errors of every step (format in plant.h). The loop
 * starts at x0 = (30, 30, 0, 0) with u_{-1} = 0 in mode 0 and runs one step
 * per replay line: Algorithm 1 with alpha = 100 (the scenario's), or the
 * fixed-mode robust MPC of mode M (0-based). It prints one line per step
 * (plant.h's print_step) and exits 0, or 1 with a message on stderr.
 *
 * Build (Linux, from the repository root, after
 * `cargo build --release -p anytime-rmpc-ffi`):
 *   cc -std=c11 -O2 -ffp-contract=off -I crates/ffi/include examples/c/closed_loop.c \
 *      target/release/libanytime_rmpc.a -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc \
 *      -o closed_loop
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "anytime_rmpc.h"
#include "plant.h"

#define MAX_MODES 16

/* Prints the failed call and the library's message; returns 1 if failed. */
static int failed(RmpcStatus status, const char *what) {
    if (status == RMPC_STATUS_OK) {
        return 0;
    }
    char msg[1024];
    rmpc_last_error(msg, sizeof msg);
    fprintf(stderr, "closed_loop: %s: %s: %s\n", what, rmpc_status_name(status), msg);
    return 1;
}

int main(int argc, char **argv) {
    const char *tables_path = NULL, *replay_path = NULL, *expect = NULL;
    int fixed_mode = -1;
    double alpha = 100.0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--fixed-mode") == 0 && i + 1 < argc) {
            fixed_mode = atoi(argv[++i]);
        } else if (strcmp(argv[i], "--alpha") == 0 && i + 1 < argc) {
            alpha = strtod(argv[++i], NULL);
        } else if (strcmp(argv[i], "--expect") == 0 && i + 1 < argc) {
            expect = argv[++i];
        } else if (!tables_path) {
            tables_path = argv[i];
        } else if (!replay_path) {
            replay_path = argv[i];
        } else {
            tables_path = NULL;
            break;
        }
    }
    if (!tables_path || !replay_path) {
        fprintf(stderr, "usage: closed_loop TABLES REPLAY [--fixed-mode M] [--alpha A] "
                        "[--expect FINGERPRINT]\n");
        return 2;
    }
    if (rmpc_abi_version() != RMPC_ABI_VERSION) {
        fprintf(stderr, "closed_loop: library ABI %u, header ABI %u\n",
                (unsigned)rmpc_abi_version(), (unsigned)RMPC_ABI_VERSION);
        return 1;
    }

    RmpcTables *tables = NULL;
    if (failed(rmpc_tables_load_file(tables_path, expect, &tables), "loading the tables")) {
        return 1;
    }
    size_t n_modes = rmpc_tables_n_modes(tables);
    if (rmpc_tables_nx(tables) != PLANT_NX || rmpc_tables_nu(tables) != PLANT_NU ||
        n_modes > MAX_MODES) {
        fprintf(stderr, "closed_loop: the tables are not for this plant\n");
        rmpc_tables_free(tables);
        return 1;
    }
    double period = rmpc_tables_period(tables);
    Plant plants[MAX_MODES];
    double eps[MAX_MODES], delay[MAX_MODES];
    for (size_t i = 0; i < n_modes; i++) {
        RmpcMode m;
        if (failed(rmpc_tables_mode(tables, i, &m), "reading a mode")) {
            rmpc_tables_free(tables);
            return 1;
        }
        plant_init(&plants[i], period, m.delay);
        eps[i] = m.eps;
        delay[i] = m.delay;
    }

    RmpcControllerOptions options = rmpc_controller_options_default();
    options.alpha = alpha;
    options.fixed_mode = fixed_mode;
    RmpcController *ctrl = NULL;
    RmpcStatus status = rmpc_controller_new(tables, &options, &ctrl);
    /* The controller shares the tables: the handle can go now. */
    rmpc_tables_free(tables);
    if (failed(status, "making the controller")) {
        return 1;
    }

    FILE *replay = fopen(replay_path, "r");
    if (!replay) {
        perror(replay_path);
        rmpc_controller_free(ctrl);
        return 1;
    }
    double x[PLANT_NX] = {30.0, 30.0, 0.0, 0.0};
    double u_prev[PLANT_NU] = {0.0, 0.0};
    uint32_t mode = 0;
    int code = 0, line_no = 0, got;
    ReplayStep step;
    if (failed(rmpc_controller_current_mode(ctrl, &mode), "reading the mode") ||
        failed(rmpc_controller_prime(ctrl, x, PLANT_NX), "priming")) {
        code = 1;
    }
    for (size_t k = 0; code == 0 && (got = replay_next(replay, &step, &line_no)) != 0; k++) {
        if (got < 0) {
            code = 1;
            break;
        }
        double u[PLANT_NU], costs[MAX_MODES];
        RmpcStepResult r;
        if (step.kind == REPLAY_MISSING) {
            status = rmpc_controller_step_missing(ctrl, &r, u, PLANT_NU, costs, n_modes);
        } else {
            double x_hat[PLANT_NX];
            for (int i = 0; i < PLANT_NX; i++) {
                x_hat[i] = x[i] + eps[mode] * step.e[i];
            }
            double latency = step.kind == REPLAY_LATE ? 2.0 * delay[mode] : delay[mode];
            status = rmpc_controller_step(ctrl, x_hat, PLANT_NX, latency, &r, u, PLANT_NU, costs,
                                          n_modes);
        }
        uint32_t next = mode;
        if (status == RMPC_STATUS_OK) {
            next = r.next_mode;
        } else if (status == RMPC_STATUS_NONE_FEASIBLE) {
            /* No input: hold the previous one and the mode. */
            memcpy(u, u_prev, sizeof u);
        } else {
            failed(status, "stepping");
            code = 1;
            break;
        }
        if (r.current_mode != mode) {
            fprintf(stderr, "closed_loop: step %zu ran in mode %u, not %u\n", k,
                    (unsigned)r.current_mode, (unsigned)mode);
            code = 1;
            break;
        }
        print_step(k, mode, next, (int)status, (int)r.estimate_fault, r.fallback ? 1 : 0, u, x,
                   costs, n_modes);
        /* The preparation phase: u_k is applied, the next sample is not
           due yet. This solves the problems of the mode in force at the
           predicted state, so that the next step stays short. */
        if (failed(rmpc_controller_prepare(ctrl, NULL), "preparing")) {
            code = 1;
            break;
        }
        double x_next[PLANT_NX];
        plant_step(&plants[mode], x, u_prev, u, x_next);
        memcpy(x, x_next, sizeof x);
        memcpy(u_prev, u, sizeof u_prev);
        mode = next;
    }
    fclose(replay);
    rmpc_controller_free(ctrl);
    return code;
}
