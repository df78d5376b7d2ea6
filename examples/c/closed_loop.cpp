// closed_loop.cpp: closed_loop.c in C++ with the RAII wrapper
// anytime_rmpc.hpp: the same arguments, the same loop, the same output.
//
//   closed_loop_cpp TABLES REPLAY [--fixed-mode M] [--alpha A] [--expect FINGERPRINT]
//
// Build (Linux, from the repository root; one command):
//   c++ -std=c++17 -O2 -ffp-contract=off -I crates/ffi/include examples/c/closed_loop.cpp
//       target/release/libanytime_rmpc.a -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
//       -o closed_loop_cpp
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "anytime_rmpc.hpp"
#include "plant.h"

int main(int argc, char **argv) try {
    std::vector<std::string> paths;
    const char *expect = nullptr;
    RmpcControllerOptions options = rmpc_controller_options_default();
    options.alpha = 100.0;
    for (int i = 1; i < argc; i++) {
        std::string a = argv[i];
        if (a == "--fixed-mode" && i + 1 < argc) {
            options.fixed_mode = std::stoi(argv[++i]);
        } else if (a == "--alpha" && i + 1 < argc) {
            options.alpha = std::stod(argv[++i]);
        } else if (a == "--expect" && i + 1 < argc) {
            expect = argv[++i];
        } else {
            paths.push_back(a);
        }
    }
    if (paths.size() != 2) {
        std::fprintf(stderr, "usage: closed_loop_cpp TABLES REPLAY [--fixed-mode M] [--alpha A] "
                             "[--expect FINGERPRINT]\n");
        return 2;
    }
    rmpc::Tables tables = rmpc::Tables::load_file(paths[0], expect);
    rmpc::Controller ctrl(tables, options);  // shares the tables
    const std::size_t n_modes = tables.n_modes();
    if (tables.nx() != PLANT_NX || tables.nu() != PLANT_NU) {
        std::fprintf(stderr, "closed_loop_cpp: the tables are not for this plant\n");
        return 1;
    }
    std::vector<Plant> plants(n_modes);
    std::vector<RmpcMode> modes(n_modes);
    for (std::size_t i = 0; i < n_modes; i++) {
        modes[i] = tables.mode(i);
        plant_init(&plants[i], tables.period(), modes[i].delay);
    }
    std::FILE *replay = std::fopen(paths[1].c_str(), "r");
    if (!replay) {
        std::perror(paths[1].c_str());
        return 1;
    }
    double x[PLANT_NX] = {30.0, 30.0, 0.0, 0.0};
    double u_prev[PLANT_NU] = {0.0, 0.0};
    std::uint32_t mode = ctrl.current_mode();
    ctrl.prime(x, PLANT_NX);
    std::vector<double> costs(n_modes);
    ReplayStep step;
    int line_no = 0, got;
    for (std::size_t k = 0; (got = replay_next(replay, &step, &line_no)) > 0; k++) {
        double u[PLANT_NU];
        RmpcStepResult r{};
        bool decided;
        if (step.kind == REPLAY_MISSING) {
            decided = ctrl.step_missing(r, u, PLANT_NU, costs.data(), n_modes);
        } else {
            double x_hat[PLANT_NX];
            for (int i = 0; i < PLANT_NX; i++) {
                x_hat[i] = x[i] + modes[mode].eps * step.e[i];
            }
            double latency = step.kind == REPLAY_LATE ? 2.0 * modes[mode].delay : modes[mode].delay;
            decided = ctrl.step(x_hat, PLANT_NX, latency, r, u, PLANT_NU, costs.data(), n_modes);
        }
        if (!decided) {
            std::memcpy(u, u_prev, sizeof u);
        }
        std::uint32_t next = decided ? r.next_mode : mode;
        print_step(k, mode, next, decided ? RMPC_STATUS_OK : RMPC_STATUS_NONE_FEASIBLE,
                   static_cast<int>(r.estimate_fault), r.fallback ? 1 : 0, u, x, costs.data(),
                   n_modes);
        ctrl.prepare();  // the preparation phase, before the next sample
        double x_next[PLANT_NX];
        plant_step(&plants[mode], x, u_prev, u, x_next);
        std::memcpy(x, x_next, sizeof x);
        std::memcpy(u_prev, u, sizeof u_prev);
        mode = next;
    }
    std::fclose(replay);
    return got < 0 ? 1 : 0;
} catch (const std::exception &e) {
    std::fprintf(stderr, "closed_loop_cpp: %s\n", e.what());
    return 1;
}
