// PredictionEvaluation: compares ball-flight predictions with ground truth, flight by flight,
// for several prediction sources (estimator + predictor chains) and spin sources at once.
//
// Consumes (all keyed by flight id):
//   predictions  per source: the stamp (time of the latest observation used), the status and
//                the predicted bounce (point, time) and hitting point (point, time);
//   spins        per spin source: stamped spin estimates (valid, spin, confidence);
//   timings      per node: compute seconds per update;
//   truth        per flight: the class label (ball-machine setting, dataset set), the first
//                bounce on the robot's half, the crossing of the hitting plane after it, and
//                the times at which the ball passed each cutoff x (from simulator labels and
//                truth states, or from the recorded flight itself: flight_truth.h).
// Produces (evaluate()): for every source, cutoff and label (and "all"):
//   hitting-point error [m] (3D distance at the plane) and time error [s] (Table 4.6, Appendix A
//   Tables 1-2), bounce-point error [m] (distance on the table plane, x-y) and time error [s]
//   (Appendix A Table 1-2, Table III); counts of flights, of flights without any prediction
//   before the cutoff, and of predictions that give no hitting point / no bounce (failed);
//   per spin source and label: the element-wise median spin (Table 4.5), the accuracy of
//   classifying each flight's spin by the nearest label median (Table 4.4) and the error of the
//   spin against the true spin just before the bounce [rad/s]; per timing source:
//   mean, p50, p99, max compute time per update; one FlightRow per flight, source and cutoff.
// The prediction "given observations up to cutoff c" is the last one of the source whose stamp
// is at or before the time the true ball passed x = x_c (flying toward -x), skipping
// "no estimate" predictions. The spin of a flight is the last valid, confident estimate at or
// before the truth bounce (spin_at = "bounce": the whole pre-bounce trajectory, as the
// dissertation's spin datasets) or before a cutoff.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace topspin::eval {

struct Cutoff {
  std::string name;  // "quarter", "net"
  double x = 0;      // m: observations while the ball is at x >= this
};

struct EvaluationOptions {
  // Default: the first quarter of the table (x = 2.055 m) and the net (x = 1.37 m, "the first
  // half of the table" of Appendix A = "the middle of the table" of Table 4.6).
  std::vector<Cutoff> cutoffs = {{"quarter", 2.055}, {"net", 1.37}};
  // "bounce" or the name of a cutoff: when the spin of a flight is taken. Default "bounce".
  std::string spin_at = "bounce";
  // When a flight's spin is compared with the true spin: "bounce", a cutoff name, or empty (the
  // same as spin_at). Default empty.
  std::string spin_error_at;
  // Smallest spin confidence used for classification. Default 0.
  double min_spin_confidence = 0.0;
  void validate() const;  // throws std::invalid_argument
};

// Status codes as in topspin.PredictedTrajectory: 0 ok, 1 no estimate, 2 hits net, 3 off table,
// 4 moving away, 5 timeout.
struct PredictionRecord {
  double stamp = 0;  // s
  int status = 1;
  bool has_bounce = false;
  Eigen::Vector3d bounce_point = Eigen::Vector3d::Zero();
  double bounce_time = 0;
  Eigen::Vector3d hit_point = Eigen::Vector3d::Zero();
  double hit_time = 0;
};

struct SpinRecord {
  double stamp = 0;
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();  // rad/s
  double confidence = 0;
};

struct FlightTruth {
  std::string label;
  std::optional<double> start_time, end_time;  // s, from labels (for predictions without flight id)
  bool has_bounce = false;                     // first contact on the robot's half
  double bounce_time = 0;
  Eigen::Vector3d bounce_point = Eigen::Vector3d::Zero();
  bool has_plane = false;                      // plane crossing after that bounce
  double plane_time = 0;
  Eigen::Vector3d plane_point = Eigen::Vector3d::Zero();
  std::vector<std::optional<double>> cutoff_times;  // per cutoff; sized by the evaluation
  std::optional<Eigen::Vector3d> spin;         // true spin just before the bounce (simulator), rad/s
};

struct Stat {
  std::vector<double> values;
  std::size_t n() const { return values.size(); }
  double mean() const;
  double median() const;
  double stddev() const;  // sample standard deviation (n - 1); 0 for n < 2
  double quantile(double q) const;
};

struct ErrorStats {
  Stat hit_pos, hit_time, bounce_pos, bounce_time;  // m, s, m, s
  int flights = 0;        // flights with truth and the cutoff reached
  int no_prediction = 0;  // no prediction (other than "no estimate") before the cutoff
  int hit_failed = 0;     // truth reaches the plane, the prediction says it will not
  int bounce_failed = 0;  // truth bounces on the robot's half, the prediction has no bounce
};

struct FlightRow {
  std::int64_t flight = -1;
  std::string label, source, cutoff;
  std::optional<double> cutoff_time;
  bool has_prediction = false;
  PredictionRecord prediction;
  std::optional<double> hit_error, hit_time_error, bounce_error, bounce_time_error;
  const FlightTruth* truth = nullptr;
};

struct SpinClassRow {
  const FlightTruth* truth = nullptr;
  std::int64_t flight = -1;
  std::string label, source, predicted;
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();
  double confidence = 0;
  bool correct = false;
};

struct SpinLabelStats {
  int flights = 0;   // with a spin estimate
  int missing = 0;   // with a label but no usable spin estimate
  int correct = 0;
  Eigen::Vector3d median = Eigen::Vector3d::Zero();  // rad/s
  Stat spin_error;   // |w - w_true| [rad/s], flights whose truth has a spin (before the bounce)
  double accuracy() const { return flights > 0 ? static_cast<double>(correct) / flights : 0.0; }
};

struct TimingStats {
  std::size_t count = 0;
  double mean_us = 0, p50_us = 0, p99_us = 0, max_us = 0;
};

struct EvaluationResult {
  std::vector<std::string> sources;       // prediction sources, in evaluation order
  std::vector<std::string> spin_sources;
  std::vector<std::string> labels;        // table order (Table 4.4 settings first)
  std::vector<std::string> cutoffs;
  int flights = 0, flights_with_bounce = 0, flights_with_plane = 0;
  // [source][cutoff][label or "all"]
  std::map<std::string, std::map<std::string, std::map<std::string, ErrorStats>>> errors;
  // [spin source][label or "all"]
  std::map<std::string, std::map<std::string, SpinLabelStats>> spin;
  std::map<std::string, TimingStats> timing;
  std::vector<FlightRow> rows;
  std::vector<SpinClassRow> spin_rows;

  const ErrorStats* find(const std::string& source, const std::string& cutoff, const std::string& label = "all") const;
};

class PredictionEvaluation {
 public:
  explicit PredictionEvaluation(EvaluationOptions options = {});
  const EvaluationOptions& options() const { return options_; }

  // Records are kept in stamp order per source and flight (a late one is inserted in place).
  void add_prediction(const std::string& source, std::int64_t flight, const PredictionRecord& p);
  void add_spin(const std::string& source, std::int64_t flight, const SpinRecord& s);
  void add_timing(const std::string& source, double seconds);
  // The truth record of a flight (created on first use, cutoff_times sized).
  FlightTruth& truth(std::int64_t flight);
  const std::map<std::int64_t, FlightTruth>& truths() const { return truths_; }
  // The flight whose [start_time, end_time] holds t (for records without a flight id), or -1.
  std::int64_t flight_at(double t) const;
  // Sources in this order first (others after, alphabetically).
  void set_source_order(std::vector<std::string> order) { order_ = std::move(order); }

  EvaluationResult evaluate() const;

 private:
  EvaluationOptions options_;
  std::vector<std::string> order_;
  std::map<std::int64_t, FlightTruth> truths_;
  std::map<std::string, std::map<std::int64_t, std::vector<PredictionRecord>>> predictions_;
  std::map<std::string, std::map<std::int64_t, std::vector<SpinRecord>>> spins_;
  std::map<std::string, std::vector<double>> timings_;
};

// Table 4.4 order of the nine ball-machine settings ("backspin_low" ... "topspin_high"): their
// rank, or -1 for another label.
int setting_rank(const std::string& label);

}  // namespace topspin::eval
