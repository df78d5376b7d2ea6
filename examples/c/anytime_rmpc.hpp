// anytime_rmpc.hpp: a small C++17 RAII wrapper over the C ABI of
// anytime-rmpc (anytime_rmpc.h). Handles are freed by destructors; a status
// other than RMPC_STATUS_OK becomes an rmpc::Error carrying the status and
// the library's message, except RMPC_STATUS_NONE_FEASIBLE from a step, which
// is an answer (no input this step), not an error: step() returns false.
//
// Header-only; link as for the C header. Licensed MIT OR Apache-2.0.
#ifndef ANYTIME_RMPC_HPP
#define ANYTIME_RMPC_HPP

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "anytime_rmpc.h"

namespace rmpc {

// The message of the last failed call on this thread.
inline std::string last_error() {
    std::size_t n = rmpc_last_error(nullptr, 0);
    std::string msg(n + 1, '\0');
    rmpc_last_error(&msg[0], msg.size());
    msg.resize(n);
    return msg;
}

// A failed call: its status and the library's message.
class Error : public std::runtime_error {
public:
    Error(RmpcStatus status, const std::string &what)
        : std::runtime_error(std::string(rmpc_status_name(status)) + ": " + what),
          status_(status) {}
    RmpcStatus status() const noexcept { return status_; }

private:
    RmpcStatus status_;
};

inline void check(RmpcStatus status) {
    if (status != RMPC_STATUS_OK) {
        throw Error(status, last_error());
    }
}

// Loaded tables; copies share them (tables are immutable and thread-safe).
class Tables {
public:
    static Tables load_file(const std::string &path, const char *expected_fingerprint = nullptr) {
        RmpcTables *t = nullptr;
        check(rmpc_tables_load_file(path.c_str(), expected_fingerprint, &t));
        return Tables(t);
    }
    static Tables load_buffer(const void *bytes, std::size_t len,
                              const char *expected_fingerprint = nullptr) {
        RmpcTables *t = nullptr;
        check(rmpc_tables_load_buffer(static_cast<const std::uint8_t *>(bytes), len,
                                      expected_fingerprint, &t));
        return Tables(t);
    }
    std::size_t nx() const { return rmpc_tables_nx(get()); }
    std::size_t nu() const { return rmpc_tables_nu(get()); }
    std::size_t n_modes() const { return rmpc_tables_n_modes(get()); }
    std::size_t horizon() const { return rmpc_tables_horizon(get()); }
    double period() const { return rmpc_tables_period(get()); }
    RmpcMode mode(std::size_t index) const {
        RmpcMode m{};
        check(rmpc_tables_mode(get(), index, &m));
        return m;
    }
    std::string fingerprint() const {
        char buf[RMPC_FINGERPRINT_LEN];
        check(rmpc_tables_fingerprint(get(), buf, sizeof buf));
        return std::string(buf);
    }
    const RmpcTables *get() const noexcept { return p_.get(); }

private:
    explicit Tables(RmpcTables *t) : p_(t, rmpc_tables_free) {}
    std::shared_ptr<RmpcTables> p_;
};

// A controller (movable, not copyable; one thread at a time).
class Controller {
public:
    explicit Controller(const Tables &tables,
                        const RmpcControllerOptions &options = rmpc_controller_options_default())
        : p_(nullptr, rmpc_controller_free) {
        RmpcController *c = nullptr;
        check(rmpc_controller_new(tables.get(), &options, &c));
        p_.reset(c);
    }
    void prime(const double *x_hat, std::size_t nx) {
        check(rmpc_controller_prime(p_.get(), x_hat, nx));
    }
    // true: `input` holds u_k; false: no feasible mode, no input this step.
    bool step(const double *x_hat, std::size_t nx, double latency, RmpcStepResult &result,
              double *input, std::size_t nu, double *costs = nullptr, std::size_t n_modes = 0) {
        return decided(rmpc_controller_step(p_.get(), x_hat, nx, latency, &result, input, nu,
                                            costs, n_modes));
    }
    bool step_missing(RmpcStepResult &result, double *input, std::size_t nu,
                      double *costs = nullptr, std::size_t n_modes = 0) {
        return decided(
            rmpc_controller_step_missing(p_.get(), &result, input, nu, costs, n_modes));
    }
    // The preparation phase after a step (outside its delay); returns the
    // number of problems solved (those of the mode in force; 0 when called
    // twice for one step).
    std::size_t prepare() {
        std::size_t solved = 0;
        check(rmpc_controller_prepare(p_.get(), &solved));
        return solved;
    }
    void reset(std::uint32_t mode, const double *u_prev = nullptr, std::size_t nu = 0) {
        check(rmpc_controller_reset(p_.get(), mode, u_prev, nu));
    }
    std::uint32_t current_mode() {
        std::uint32_t m = 0;
        check(rmpc_controller_current_mode(p_.get(), &m));
        return m;
    }

private:
    static bool decided(RmpcStatus s) {
        if (s == RMPC_STATUS_NONE_FEASIBLE) {
            return false;
        }
        check(s);
        return true;
    }
    std::unique_ptr<RmpcController, void (*)(RmpcController *)> p_;
};

}  // namespace rmpc

#endif  // ANYTIME_RMPC_HPP
