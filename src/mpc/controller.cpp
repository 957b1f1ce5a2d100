#include "trackmpc/mpc/controller.hpp"

namespace trackmpc::mpc {

const char* to_string(TerminalKind kind) noexcept {
  switch (kind) {
    case TerminalKind::InvariantSet: return "invariant set";
    case TerminalKind::Equality: return "equality";
    case TerminalKind::None: return "none";
  }
  return "unknown";
}

const char* to_string(QpCoordinates kind) noexcept {
  switch (kind) {
    case QpCoordinates::Auto: return "auto";
    case QpCoordinates::Inputs: return "inputs";
    case QpCoordinates::TerminalState: return "terminal state";
  }
  return "unknown";
}

const char* to_string(Fallback fallback) noexcept {
  switch (fallback) {
    case Fallback::None: return "none";
    case Fallback::ShiftedPlan: return "shifted plan";
    case Fallback::TerminalLaw: return "terminal law";
    case Fallback::SteadyInput: return "steady input";
  }
  return "unknown";
}

const Vector& Controller::no_disturbance() noexcept {
  static const Vector empty;
  return empty;
}

}  // namespace trackmpc::mpc
