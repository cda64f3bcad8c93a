// MagnusSpinTracker: the per-flight logic of estimation/MagnusSpin (magnus_spin_node.cpp has its
// contract and the reasons for each rule), as a class that estimation/FusedSpin runs too: the
// flight and bounce bookkeeping, the Magnus fit of the current segment, the pre-bounce spin
// carried through the bounce model, and the expected opening spin of the recent flights.
//
// add() takes one observation and returns what MagnusSpin publishes for it, plus the segment's
// events (new flight, bounce: the velocity just before the contact) that a fusing node needs to
// carry its own spin through the same bounce.
#pragma once

#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <topspin/messages.h>
#include <topspin/node.h>

#include "node_common.h"
#include "topspin/estimation/magnus_spin_fit.h"

namespace topspin::estimation::nodes {

class MagnusSpinTracker {
 public:
  // The parameters of estimation/MagnusSpin (its own, and the physics, bounce, bounce model and
  // segmentation groups).
  static void add_params(NodeSpec& spec);
  // Throws std::invalid_argument for options the fit refuses (add_params's rule builds one, so a
  // graph that validates never gets there).
  explicit MagnusSpinTracker(const Params& p);

  struct Update {
    msg::SpinEstimate spin;                      // what MagnusSpin publishes (same stamp)
    bool rejected = false;                       // the observation was refused (not finite, not later)
    FlightSplitter::Step step;                       // valid unless rejected
    // At a bounce: the ball's velocity just before the contact (a polynomial through the ended
    // segment), where the segment had enough observations.
    std::optional<Eigen::Vector3d> velocity_before_bounce;
    double seconds = 0;                          // compute time of the fit
    std::vector<std::string> warnings;           // to log (rate-limited by the node)
  };
  Update add(const msg::BallObservation& m, Time stamp);

  // Summary keys of MagnusSpin (timing not included).
  void report(NodeContext& ctx) const;
  double k_m() const { return k_m_; }
  const TableBounceModel& bounce_model() const { return bounce_; }
  std::int64_t flight() const { return book_->flight(); }

 private:
  // The spin published in place of the segment's own fits: the previous segment's carried
  // through the bounce, or the expected one (expect_from_flights).
  struct SubstituteSpin {
    Eigen::Vector3d spin;
    double confidence = 0;
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    bool expected = false;
    bool through_bounce = false;  // the pre-bounce spin refitted through the bounce (fit_through_bounce)
  };
  bool approaching() const;
  void end_opening_segment();
  std::optional<SubstituteSpin> expectation() const;
  std::string k_m_text() const;

  // fit_through_bounce: the pre-bounce spin refitted with the post-bounce observations
  // (fit_spin_through_bounce), put through the bounce model in place of the carried one.
  void refit_through_bounce();

  std::optional<MagnusSpinFitter> fitter_;
  std::optional<domain::BallFlightModel> model_;
  SpinFitOptions fit_options_;
  bool through_bounce_ = false;
  double through_bounce_velocity_stddev_ = 0.1;
  int through_bounce_min_ = 6;
  // The first bounce of the segment with a fit of its own: that fit, the contact time and the
  // velocity just before it (a quadratic through the last pre-bounce observations).
  std::optional<SpinEstimate> pre_bounce_fit_;
  double bounce_time_ = 0;
  Eigen::Vector3d velocity_before_ = Eigen::Vector3d::Zero();
  std::int64_t fitted_through_bounce_ = 0;
  std::optional<FlightSplitter> book_;
  TableBounceModel bounce_;
  std::deque<Observation> segment_;
  std::optional<SpinEstimate> last_fit_;
  std::optional<SubstituteSpin> carried_;
  std::optional<Time> last_stamp_;
  std::size_t expect_from_ = 0;
  double confidence_scale_ = 30.0;
  std::deque<Eigen::Vector3d> recent_openings_;
  std::optional<Eigen::Vector3d> opening_fit_;
  bool opening_ = false, expectation_offered_ = false;
  double k_m_ = 0;
  bool accept_ill_ = false, carry_ = true, carry_until_confident_ = true;
  int max_obs_ = 120;
  std::int64_t estimates_ = 0, carried_count_ = 0, expected_count_ = 0, no_estimates_ = 0, rejected_ = 0,
               flights_ = 0, implausible_ = 0;
};

}  // namespace topspin::estimation::nodes
