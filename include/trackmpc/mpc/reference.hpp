#pragma once
// The reference r(t) a controller tracks, with preview: every controller receives a window
// r(t), r(t + T_s), ..., r(t + h T_s) (columns), of which the set-point controllers read the
// first column and the trajectory controllers as many as their preview() says.
//
// Kinds (set-up builds them, allocating and validating; evaluation is real-time safe):
//   constant       r(t) = r0
//   piecewise      r(t) = values[i] for times[i] <= t < times[i+1] (zero-order hold; values[0]
//                  before times[0]); the seed's setpoint schedules (Fig. 1, Fig. 2)
//   ramp           r(t) = initial + slope · max(0, t − start)
//   sine           r(t) = offset + amplitude ∘ sin(2π t / period + phase)
//   sampled        a planned trajectory sampled every dt from t0 (p x K samples), linear
//                  interpolation, the last sample held after the end (or repeated with period
//                  K·dt when periodic: the periodic references of Limon et al. 2016)
// Times are in seconds; a discrete-time design with sample time 1 reads t as the sample index.
#include <cstdint>
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"

namespace trackmpc::mpc {

class Reference {
 public:
  enum class Kind : std::uint8_t { Constant, Piecewise, Ramp, Sine, Sampled };

  /// An empty (size 0) reference; a controller given it reports InvalidInput.
  Reference() = default;

  static Reference constant(Vector value);
  /// times strictly increasing and finite, one finite value (all of one size) per time.
  static Reference piecewise(std::vector<double> times, std::vector<Vector> values);
  static Reference ramp(Vector initial, Vector slope, double start = 0.0);
  /// period > 0; offset and amplitude of one size.
  static Reference sine(Vector offset, Vector amplitude, double period, double phase = 0.0);
  /// samples: p x K (K >= 1), dt > 0; sample j at t0 + j·dt.
  static Reference sampled(Matrix samples, double dt, double t0 = 0.0, bool periodic = false);

  Kind kind() const noexcept { return kind_; }
  Index size() const noexcept { return size_; }  ///< p, the number of outputs

  /// r(t) into r (size p). Real-time safe. Ok, or InvalidInput (r unchanged) for a wrong-sized
  /// r, an empty reference or a non-finite t.
  Status value(double t, VectorRef r) const noexcept;
  /// Columns r(t + j·dt), j = 0..window.cols()−1, into `window` (p rows). Real-time safe. Ok,
  /// or InvalidInput for a wrong row count, an empty reference or a non-finite t or dt.
  Status window(double t, double dt, MatrixRef window) const noexcept;

  /// Piecewise only: the index of the segment that holds at t (0 for the other kinds).
  std::size_t segment(double t) const noexcept;
  /// Piecewise: the switching times and values; constant: {0} and {r0}. Empty otherwise.
  const std::vector<double>& times() const noexcept { return times_; }
  const std::vector<Vector>& values() const noexcept { return values_; }
  /// The distinct values a piecewise or constant reference takes (in order of first use).
  std::vector<Vector> distinct_values() const;
  /// Ramp: initial, slope, start; sine: offset, amplitude, period, phase; sampled: samples, dt,
  /// t0, periodic.
  const Vector& initial() const noexcept { return a_; }
  const Vector& slope() const noexcept { return b_; }
  const Vector& offset() const noexcept { return a_; }
  const Vector& amplitude() const noexcept { return b_; }
  double start() const noexcept { return t0_; }
  double period() const noexcept { return period_; }
  double phase() const noexcept { return phase_; }
  const Matrix& samples() const noexcept { return samples_; }
  double sample_time() const noexcept { return dt_; }
  bool periodic() const noexcept { return periodic_; }

 private:
  void sampled_value(double t, VectorRef r) const noexcept;

  Kind kind_ = Kind::Constant;
  Index size_ = 0;
  std::vector<double> times_;
  std::vector<Vector> values_;
  Vector a_, b_;
  double t0_ = 0.0, period_ = 1.0, phase_ = 0.0, dt_ = 1.0;
  Matrix samples_;
  bool periodic_ = false;
};

const char* to_string(Reference::Kind kind) noexcept;

}  // namespace trackmpc::mpc
