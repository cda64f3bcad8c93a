// Shared helpers of the ball tests: a synthetic ground-truth flight (the flight model integrated
// with a much finer step than the estimators use, table bounces by bisection), sampling into
// noisy observations (seeded), and a reader for the MPI launcher flights in ../shared/data.
#pragma once

#include <cmath>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "topspin/domain/ball_physics.h"
#include "topspin/estimation/observation.h"

namespace topspin::ball_test {

using domain::BallState;
using estimation::Observation;

struct TruthSample {
  BallState state;
  bool post_bounce = false;
};

struct TruthFlight {
  std::vector<TruthSample> samples;  // at the requested sample times
  std::vector<domain::TableContact> contacts;
  std::optional<BallState> plane_crossing;  // first crossing of plane_x toward -x
};

// Integrates the flight model from `start` with RK4 at `truth_step` (default 0.1 ms) for
// `duration`, bouncing on the table (contact located by bisection to 1e-9 s), recording the
// state at start.t + k / rate. Stops at the floor level (z < -0.5) or after duration.
inline TruthFlight simulate_truth(const domain::BallFlightModel& model, const BallState& start,
                                  double duration, double rate = 150.0, double truth_step = 1e-4,
                                  double plane_x = domain::kDefaultHittingPlaneX,
                                  const domain::BounceOptions& bounce = {},
                                  const domain::TableGeometry& table = {}) {
  TruthFlight out;
  const double r = model.radius();
  BallState s = start;
  int next_k = 0;
  bool post = false;
  const double t_end = start.t + duration;
  while (s.t < t_end && s.position.z() > -0.5) {
    double h = truth_step;
    BallState n = model.step_rk4(s, h);
    // Contact inside this step: bisection on the fraction.
    if (n.position.z() < r && s.position.z() >= r && table.on_table(n.position.x(), n.position.y())) {
      double lo = 0, hi = h;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (model.step_rk4(s, mid).position.z() < r) hi = mid; else lo = mid;
      }
      h = 0.5 * (lo + hi);
      n = model.step_rk4(s, h);
      // samples before the contact
      while (start.t + next_k / rate <= n.t) {
        const double ts = start.t + next_k / rate;
        out.samples.push_back({model.step_rk4(s, ts - s.t), post});
        ++next_k;
      }
      domain::TableContact c;
      c.before = n;
      c.after = domain::apply_bounce(n, bounce);
      c.on_robot_half = n.position.x() < table.net_x;
      out.contacts.push_back(c);
      s = c.after;
      post = true;
      continue;
    }
    if (!out.plane_crossing && n.position.x() <= plane_x && s.position.x() > plane_x) {
      double lo = 0, hi = h;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (model.step_rk4(s, mid).position.x() <= plane_x) hi = mid; else lo = mid;
      }
      out.plane_crossing = model.step_rk4(s, 0.5 * (lo + hi));
    }
    while (start.t + next_k / rate <= n.t) {
      const double ts = start.t + next_k / rate;
      out.samples.push_back({model.step_rk4(s, ts - s.t), post});
      ++next_k;
    }
    s = n;
  }
  return out;
}

// Noisy observations of the truth samples (Gaussian, per axis, seeded). Only samples that pass
// `keep` (default: all) are returned.
template <typename Keep>
std::vector<Observation> observe(const TruthFlight& truth, double noise_stddev, std::uint64_t seed,
                                 Keep keep) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise_stddev);
  std::vector<Observation> out;
  for (const auto& s : truth.samples) {
    const Eigen::Vector3d noise(n(rng), n(rng), n(rng));
    if (!keep(s)) continue;
    out.push_back({s.state.t, s.state.position + (noise_stddev > 0 ? noise : Eigen::Vector3d::Zero())});
  }
  return out;
}

inline std::vector<Observation> observe(const TruthFlight& truth, double noise_stddev, std::uint64_t seed) {
  return observe(truth, noise_stddev, seed, [](const TruthSample&) { return true; });
}

// Every observation through an observation filter (estimation::OutlierFilter: add() and flush()
// each return the observations released), then its flush: what it released, in order.
template <typename Filter>
std::vector<Observation> released_by(Filter& filter, const std::vector<Observation>& obs) {
  std::vector<Observation> released;
  for (const auto& o : obs) {
    const auto r = filter.add(o);
    released.insert(released.end(), r.begin(), r.end());
  }
  const auto r = filter.flush();
  released.insert(released.end(), r.begin(), r.end());
  return released;
}

// Typical incoming balls from the opponent's end (ball-machine-like), spin in rad/s:
// topspin w_y < 0, backspin w_y > 0 (Table 4.5 signs for a ball flying toward -x).
inline BallState launch(const Eigen::Vector3d& velocity, const Eigen::Vector3d& spin,
                        const Eigen::Vector3d& position = Eigen::Vector3d(2.9, 0.0, 0.25)) {
  BallState s;
  s.t = 0.0;
  s.position = position;
  s.velocity = velocity;
  s.spin = spin;
  return s;
}

// --- MPI launcher flights (../shared/data/mpi-ball-trajectories, BSD-3-Clause) ---------------
// Frame conversion per the dataset README: x' = 2.74 - x, y' = -y, z' = z - table_height.
// The README estimates the table surface at z = 0.745 m from the lowest samples; the contact
// points fitted in bounce_real_data_test (where the pre- and post-bounce parabolas meet, ball
// centre one radius above the surface) put it at 0.740 m, which is used here.
inline constexpr double kMpiTableHeightReadme = 0.745;
inline constexpr double kMpiTableHeight = 0.740;

struct MpiFlight {
  std::string file;   // relative to the dataset folder, e.g. "topspin/000.csv"
  std::string set;    // topspin, backspin, no_spin, no_spin_robot_simple
  std::vector<Observation> observations;  // in the topspin table frame
};

inline std::string mpi_dir() { return std::string(TOPSPIN_SHARED_DIR) + "/data/mpi-ball-trajectories"; }
// The data lives outside the repository (../shared); tests that need it skip without it.
inline bool mpi_data_available() { return std::ifstream(mpi_dir() + "/index.csv").good(); }

inline std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  return out;
}

// Reads one flight file; throws std::runtime_error naming file and line on malformed input.
inline std::vector<Observation> read_mpi_csv(const std::string& path, double table_height = kMpiTableHeight) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::vector<Observation> out;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1) {
      if (line.rfind("t,x,y,z", 0) != 0) throw std::runtime_error(path + ":1: expected header t,x,y,z");
      continue;
    }
    if (line.empty()) continue;
    const auto f = split_csv(line);
    if (f.size() != 4) throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 4 fields");
    try {
      const double t = std::stod(f[0]), x = std::stod(f[1]), y = std::stod(f[2]), z = std::stod(f[3]);
      out.push_back({t, Eigen::Vector3d(2.74 - x, -y, z - table_height)});
    } catch (const std::exception&) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": not a number");
    }
  }
  return out;
}

inline std::vector<MpiFlight> read_mpi_flights(double table_height = kMpiTableHeight) {
  const std::string dir = mpi_dir();
  std::ifstream index(dir + "/index.csv");
  if (!index) throw std::runtime_error("cannot open " + dir + "/index.csv");
  std::string line;
  std::getline(index, line);  // header
  std::vector<MpiFlight> flights;
  while (std::getline(index, line)) {
    if (line.empty()) continue;
    const auto f = split_csv(line);
    if (f.size() < 2) throw std::runtime_error("index.csv: malformed line: " + line);
    flights.push_back({f[0], f[1], read_mpi_csv(dir + "/" + f[0], table_height)});
  }
  return flights;
}

// --- Measured bounce of a recorded flight ----------------------------------------------------
// Polynomial fits on both sides of the lowest sample: before the contact a quadratic per axis
// (up to `pre_window` samples), after it x and y linear and z a parabola with the pre-bounce
// curvature (few samples there). The contact time is where the two z curves meet; samples are
// re-assigned to the sides of that time and the fit repeated.
struct MeasuredBounce {
  bool valid = false;
  double t = 0;                    // contact time [s]
  Eigen::Vector3d point;           // ball centre at contact (pre-bounce fit) [m]
  Eigen::Vector3d v_before, v_after;  // [m/s]
  int pre_samples = 0, post_samples = 0;
  std::size_t first_post_index = 0;   // index of the first observation after the contact
};

inline MeasuredBounce measure_bounce(const std::vector<Observation>& obs, int pre_window = 12,
                                     int post_window = 8, int min_post = 3) {
  MeasuredBounce mb;
  if (obs.size() < 10) return mb;
  std::size_t k = 0;
  for (std::size_t i = 1; i < obs.size(); ++i)
    if (obs[i].position.z() < obs[k].position.z()) k = i;
  double tc = obs[k].t;
  for (int iter = 0; iter < 4; ++iter) {
    std::vector<const Observation*> pre, post;
    for (const auto& o : obs) (o.t < tc ? pre : post).push_back(&o);
    if (static_cast<int>(pre.size()) < 6 || static_cast<int>(post.size()) < min_post) return MeasuredBounce{};
    if (static_cast<int>(pre.size()) > pre_window) pre.erase(pre.begin(), pre.end() - pre_window);
    if (static_cast<int>(post.size()) > post_window) post.resize(static_cast<std::size_t>(post_window));
    // Pre: quadratic per axis in u = t - tc.
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d atb = Eigen::Matrix3d::Zero();
    for (const auto* o : pre) {
      const double u = o->t - tc;
      const Eigen::Vector3d row(1, u, u * u);
      ata += row * row.transpose();
      atb += row * o->position.transpose();
    }
    const Eigen::Matrix3d c = ata.ldlt().solve(atb);  // rows: c0, c1, c2; cols: x y z
    const double curv_z = c(2, 2);
    // Post: x, y linear; z = d0 + d1 u + curv_z u^2.
    Eigen::Matrix2d btb = Eigen::Matrix2d::Zero();
    Eigen::Matrix<double, 2, 3> btc = Eigen::Matrix<double, 2, 3>::Zero();
    for (const auto* o : post) {
      const double u = o->t - tc;
      const Eigen::Vector2d row(1, u);
      Eigen::Vector3d y = o->position;
      y.z() -= curv_z * u * u;
      btb += row * row.transpose();
      btc += row * y.transpose();
    }
    const Eigen::Matrix<double, 2, 3> d = btb.ldlt().solve(btc);
    // Intersection of the z curves: c0 + c1 u + c2 u^2 = d0 + d1 u + curv_z u^2 -> linear in u.
    const double du = (d(0, 2) - c(0, 2)) / (c(1, 2) - d(1, 2));
    if (!std::isfinite(du) || std::abs(du) > 0.05) return MeasuredBounce{};
    const double u = du;
    tc += u;
    mb.t = tc;
    mb.point = Eigen::Vector3d(c(0, 0) + c(1, 0) * u + c(2, 0) * u * u, c(0, 1) + c(1, 1) * u + c(2, 1) * u * u,
                               c(0, 2) + c(1, 2) * u + c(2, 2) * u * u);
    mb.v_before = Eigen::Vector3d(c(1, 0) + 2 * c(2, 0) * u, c(1, 1) + 2 * c(2, 1) * u, c(1, 2) + 2 * c(2, 2) * u);
    mb.v_after = Eigen::Vector3d(d(1, 0), d(1, 1), d(1, 2) + 2 * curv_z * u);
    mb.pre_samples = static_cast<int>(pre.size());
    mb.post_samples = static_cast<int>(post.size());
  }
  mb.first_post_index = 0;
  while (mb.first_post_index < obs.size() && obs[mb.first_post_index].t < mb.t) ++mb.first_post_index;
  mb.valid = mb.v_before.z() < 0 && mb.v_after.z() > 0;
  return mb;
}

// Least-squares fit of the bounce model's rows to measured bounces (spin from the Magnus fit):
// vz+ = -e vz-, vx+ = alpha vx- + beta wy-, vy+ = alpha vy- - beta wx- (isotropic table).
// The spin rows are kept at their defaults (no spin after the bounce is measured).
inline domain::BounceOptions fit_bounce_options(const std::vector<MeasuredBounce>& bounces,
                                                const std::vector<Eigen::Vector3d>& spins) {
  domain::BounceOptions o;
  double szz = 0, szz2 = 0;
  Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
  Eigen::Vector2d atb = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < bounces.size(); ++i) {
    const auto& b = bounces[i];
    szz += b.v_after.z() * b.v_before.z();
    szz2 += b.v_before.z() * b.v_before.z();
    const Eigen::Vector2d rx(b.v_before.x(), spins[i].y());
    ata += rx * rx.transpose();
    atb += rx * b.v_after.x();
    const Eigen::Vector2d ry(b.v_before.y(), -spins[i].x());
    ata += ry * ry.transpose();
    atb += ry * b.v_after.y();
  }
  if (szz2 <= 0 || bounces.empty()) return o;
  const Eigen::Vector2d ab = ata.ldlt().solve(atb);
  o.normal_restitution = -szz / szz2;
  o.tangential_x = o.tangential_y = ab(0);
  o.spin_to_vx = ab(1);
  o.spin_to_vy = -ab(1);
  return o;
}

}  // namespace topspin::ball_test
