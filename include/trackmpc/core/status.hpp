#pragma once
// Numerical outcomes of real-time functions. They are returned, never thrown.
#include <cstdint>

namespace trackmpc {

enum class Status : std::uint8_t {
  Ok,                ///< done (non-optimising functions: estimator update, evaluation, ...)
  Optimal,           ///< an optimisation solved to the requested tolerances
  PrimalInfeasible,  ///< no point satisfies the constraints (certificate available)
  DualInfeasible,    ///< the problem is unbounded below
  MaxIterations,     ///< the iteration cap was reached before convergence
  TimeLimit,         ///< the time limit was reached before convergence
  NumericalFailure,  ///< a factorisation or step failed; the result is not to be trusted
  InvalidInput,      ///< NaN/Inf or wrong-sized data passed to a real-time function
  NotSetUp,          ///< called before the object was set up
  Singular,          ///< a singular configuration (e.g. zero thrust in differential flatness)
  Working,           ///< a multi-step run has more steps to do
};

/// A short, stable, human-readable name ("optimal", "primal infeasible", ...).
const char* to_string(Status status) noexcept;

/// True for Ok and Optimal.
constexpr bool is_success(Status status) noexcept {
  return status == Status::Ok || status == Status::Optimal;
}

}  // namespace trackmpc
