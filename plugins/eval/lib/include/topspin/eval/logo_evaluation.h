// LogoEvaluation: the logo methods against the simulator's truth, crop by crop (the
// dissertation's Table 4.3: vector angle and geodesic error per image, Appendix B III-E).
//
// Consumes: the truth's orientation over time (table_from_ball with its spin, in time order: the
// simulator's truth states), and per logo source the logo observations of the crops (stamp,
// status, logo centre in the crop's view frame, the crop's table_from_view, the pose where the
// method gives one).
// Produces (per source): crops scored; the visibility classification (the truth says visible
// when the logo's centre faces the camera: its view-frame z < 0); the vector angle between the
// found and the true logo centre [deg] over crops both call visible; the geodesic distance in
// SO(3) [deg] between the estimated and the true view_from_ball over the same crops, where the
// method estimates the pose.
// A record is scored against the truth at its stamp (the sample at or before it turned on by its
// spin): the truth must have arrived first (the simulator publishes it before the cameras see
// it). Records without table_from_view (crops from a folder), or with no truth within
// max_truth_gap, are counted as unscored.
#pragma once

#include <deque>
#include <map>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "topspin/eval/prediction_evaluation.h"

namespace topspin::eval {

struct LogoRecord {
  double stamp = 0;                 // s
  bool visible = false;             // the method found the logo
  bool scorable = true;             // false: bad crop or no ball (not a visibility verdict)
  Eigen::Vector3d logo_view = Eigen::Vector3d::UnitZ();
  std::optional<Eigen::Quaterniond> view_from_ball;
  std::optional<Eigen::Quaterniond> table_from_view;
};

struct LogoSourceStats {
  int records = 0, unscored = 0, not_scorable = 0;
  int scored = 0, truth_visible = 0, found = 0, both_visible = 0, visibility_correct = 0;
  Stat vector_angle_deg, geodesic_deg;
  double visibility_accuracy() const { return scored > 0 ? static_cast<double>(visibility_correct) / scored : 0.0; }
};

class LogoEvaluation {
 public:
  // A truth sample (time order; older ones are dropped).
  void add_truth(double t, const Eigen::Quaterniond& table_from_ball, const Eigen::Vector3d& spin);
  // Scores one record of a source against the truth at its stamp.
  void add(const std::string& source, const LogoRecord& record);
  const std::map<std::string, LogoSourceStats>& stats() const { return stats_; }
  // Largest distance from a truth sample [s]. Default 0.005.
  double max_truth_gap = 0.005;

 private:
  struct Sample {
    double t;
    Eigen::Quaterniond q;
    Eigen::Vector3d w;
  };
  std::optional<Eigen::Quaterniond> truth_at(double t) const;
  std::deque<Sample> truth_;
  std::map<std::string, LogoSourceStats> stats_;
};

}  // namespace topspin::eval
