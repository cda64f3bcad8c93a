// OutlierFilter: removes 3D observations that do not belong to the ball's trajectory, in front
// of any estimator (dissertation Appendix B, section IV-B).
//
// Consumes: the raw stream of Observations (any number of flights).
// Produces: the accepted Observations, in time order, released by add() (zero, one or several
//           per call); rejected ones are counted and kept in rejected().
//
// Algorithm. Start-up (the paper's procedure): the first `startup_count` (20) observations of a
// flight are buffered; a polynomial is fitted to the last `queue_size` (5) of them and predicts
// the one before; if the distance exceeds `threshold` it is an outlier, otherwise it joins the
// front of the queue and the queue's last element leaves; this walks back to the first
// observation and removes, e.g., the player's hand detected before the ball leaves it. When the
// walk reaches a bounce (the prediction falls below the table), the observations before it are
// decided by the consensus search described below instead (a serve bounces on the server's half
// within the first 20 frames; the old walk restarted from one point there and kept everything
// before the bounce unchecked, hand detections included). The
// accepted start-up observations are then released together (so the estimators start
// `startup_count` frames late: lower startup_count to trade robustness for latency).
// After start-up (an extension of the paper's start-up check to the rest of the flight): each new
// observation is compared with the extrapolation of a fit to the last `queue_size` accepted ones.
// A prediction that falls below the table surface is reflected (bounce-aware) and the queue
// restarts after the bounce. Every fit subtracts the known gravity first (a ballistic prior), so
// that a short queue (fewer than degree + 3 points: after a bounce or a new piece) is fitted by a
// straight line in the gravity-compensated positions, whose one-step extrapolation amplifies the
// noise ~1.5x instead of ~4.4x for a quadratic through 3 points; a full queue gives exactly the
// paper's polynomial.
// A rejected observation is held back. While anything is held back, the filter no longer trusts
// the old trajectory alone: an observation that fits it is held back too (marked as fitting)
// and released only when `old_confirm_count` (2) consecutive observations fit the old trajectory
// (then the held-back misses are lone outliers). The held-back observations (at most
// `confirm_window`) are searched for a new piece of trajectory (racket hit, an unmodelled bounce)
// RANSAC-style (Fischler & Bolles 1981): every pair defines a ballistic line (known gravity,
// speed <= max_speed), its consensus within `threshold` is refitted, members must lie within
// `confirm_threshold` of the refit and pass a leave-one-out check (the line through the other
// members predicts each within `threshold`: a hand detection far in time from the ball frames
// has a leverage near 1 and hides in a tiny residual), and the largest set of at least
// `confirm_count` observations starts the new piece; its members are released, the others
// rejected. Why: in a rally the player's stroke comes without a time gap, and for ~0.08 s the
// detector also sees the player's hand/racket 5-25 cm from the ball on the +x side: exactly where
// the old ball (flying toward +x) would have been one or two frames later. Accepting such a hand
// detection because it fits the old trajectory made it the first point of the estimator's new
// flight (tests/estimation_outliers). Cost: one frame of delay for the first observation after
// a lone outlier; none on a clean flight.
// A gap longer than max_gap starts a new flight (start-up again).
//
// Options that matter: threshold (noise vs. outlier size), startup_count (latency), queue_size,
// degree, confirm_count and confirm_threshold (how fast and how surely a new piece starts).
#pragma once

#include <deque>
#include <optional>
#include <vector>

#include "topspin/estimation/observation.h"

namespace topspin::estimation {

struct OutlierFilterOptions {
  // Observations buffered for the backward start-up check (>= queue_size + 1). Default 20.
  int startup_count = 20;
  // Observations in the fitted queue (>= degree + 1). Default 5 (paper).
  int queue_size = 5;
  // Degree of the queue polynomial, 1..3. Default 2: the paper refers to its cubic fit, but a
  // cubic through 5 noisy points extrapolates the noise by a factor ~3 more than a quadratic.
  int degree = 2;
  // Largest distance [m] between prediction and observation for an inlier. Default 0.03
  // (about 4 sigma of the quadratic's one-step extrapolation at 3 mm noise, 150 Hz).
  double threshold = 0.03;
  // Smallest consensus (observations) that starts a new trajectory piece from held-back
  // observations (>= 2). Default 3: a new piece is released 3 ball frames after a racket hit.
  int confirm_count = 3;
  // Largest distance [m] of a consensus member from the consensus' ballistic line fit.
  // Default 0.015 (about 3.5 sigma of a line fit's residual at 2.5 mm noise; hand detections
  // lie >= 0.05 m from the ball).
  double confirm_threshold = 0.015;
  // Held-back observations searched for a new piece (>= confirm_count); older ones are
  // rejected. Default 8 (53 ms at 150 Hz).
  int confirm_window = 8;
  // Consecutive observations that must fit the old trajectory, while others are held back,
  // before the old trajectory is trusted again (>= 1; 1 releases the first fitting observation at once). Default 2.
  int old_confirm_count = 2;
  // Largest speed [m/s] of a new-piece hypothesis (two held-back observations). Default 30.
  double max_speed = 30.0;
  // Start-up: decide the observations before a bounce by the consensus search (true) or, as
  // the paper's walk does, by the mirrored prediction (false). Default true.
  bool startup_bounce_consensus = true;
  // Gravity [m/s^2] subtracted (along -z) before every fit; 0 fits plain polynomials.
  // Default 9.81.
  double gravity = 9.81;
  // A time gap longer than this [s] starts a new flight. Default 0.1.
  double max_gap = 0.1;
  // Ball radius [m] and normal restitution used for the bounce-aware prediction.
  double ball_radius = 0.02;
  double surface_z = 0.0;  // the table surface's z (TableGeometry::surface_z)
  double normal_restitution = 0.97;
};

class OutlierFilter {
 public:
  // Throws std::invalid_argument on invalid options.
  explicit OutlierFilter(const OutlierFilterOptions& options = {});

  // Feeds one observation; returns the observations released by this call (time order).
  // Non-finite or non-increasing-time observations are rejected (counted, never released).
  std::vector<Observation> add(const Observation& obs);
  // Releases what is still buffered (end of stream): the start-up buffer after its backward
  // check, and nothing of the held-back candidates unless they are confirmed.
  std::vector<Observation> flush();
  // Forgets everything, counters included.
  void reset();

  int accepted_count() const { return accepted_; }
  int rejected_count() const { return rejected_total_; }
  // The most recent rejected observations (at most 1000 kept).
  const std::deque<Observation>& rejected() const { return rejected_; }
  // True while the start-up buffer is being filled.
  bool in_startup() const { return startup_; }

 private:
  struct Held {
    Observation obs;
    bool fits_old = false;  // within threshold of the old trajectory's extrapolation
  };
  std::vector<Observation> run_startup_check();
  bool predict(const std::deque<Observation>& queue, double t, Eigen::Vector3d* prediction,
               bool* below_table) const;
  // Forward phase with held-back observations; appends what is released to *out.
  void resolve_held(std::vector<Observation>* out);
  // RANSAC search for a new piece in held_; true (and the member flags) if one is found.
  bool find_new_piece(std::vector<char>* members) const;
  // The same search over any observations (time order): the largest ballistic consensus of at
  // least confirm_count members; true (and the member flags) if one is found.
  bool find_consensus(const std::vector<Observation>& pts, std::vector<char>* members) const;
  void reject(const Observation& obs);
  // Forward phase for one observation; appends what is released to *out.
  void forward(const Observation& obs, std::vector<Observation>* out);
  // Releases obs into the queue (bounce-aware) and *out.
  void accept(const Observation& obs, std::vector<Observation>* out);

  OutlierFilterOptions options_;
  bool startup_ = true;
  std::vector<Observation> startup_buffer_;
  std::deque<Observation> queue_;     // last accepted observations (forward phase)
  std::vector<Held> held_;            // held-back observations awaiting a decision
  std::deque<Observation> rejected_;
  int rejected_total_ = 0;
  std::optional<double> last_t_;
  int accepted_ = 0;
};

}  // namespace topspin::estimation
