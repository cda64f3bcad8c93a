#include "topspin/eval/model_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "topspin/domain/friction_bounce.h"

namespace topspin::eval {
namespace {

// Least squares of rows (a_i . x = b_i) by the normal equations; false if singular.
template <int N>
bool solve_ls(const Eigen::Matrix<double, N, N>& ata, const Eigen::Matrix<double, N, 1>& atb,
              Eigen::Matrix<double, N, 1>* x) {
  const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(ata);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return false;
  *x = ldlt.solve(atb);
  return x->allFinite();
}

}  // namespace

FlightModelFit fit_flight_model(const std::vector<std::vector<FlightSample3>>& tracks, double min_speed) {
  FlightModelFit fit;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  double btb = 0;
  int rows = 0;
  for (const auto& tr : tracks) {
    for (std::size_t i = 1; i + 1 < tr.size(); ++i) {
      const double dt = tr[i + 1].t - tr[i - 1].t;
      const auto& s = tr[i];
      if (!(dt > 0) || s.velocity.norm() < min_speed || !s.velocity.allFinite() || !s.spin.allFinite()) continue;
      const Eigen::Vector3d a = (tr[i + 1].velocity - tr[i - 1].velocity) / dt;
      if (!a.allFinite()) continue;
      const Eigen::Vector3d drag = -s.velocity.norm() * s.velocity;   // times k_D
      const Eigen::Vector3d magnus = s.spin.cross(s.velocity);        // times k_M
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d row(drag(k), magnus(k), k == 2 ? -1.0 : 0.0);  // unknowns k_D, k_M, g
        ata += row * row.transpose();
        atb += row * a(k);
        btb += a(k) * a(k);
        ++rows;
      }
    }
  }
  fit.samples = rows / 3;
  Eigen::Vector3d x;
  if (rows < 6 || !solve_ls<3>(ata, atb, &x)) return fit;
  fit.k_d = x(0);
  fit.k_m = x(1);
  fit.gravity = x(2);
  const double ss = std::max(0.0, btb - 2 * x.dot(atb) + x.dot(ata * x));
  fit.rms = std::sqrt(ss / rows);
  fit.valid = true;
  return fit;
}

BounceModelFit fit_bounce_model(std::span<const Contact> contacts) {
  BounceModelFit f;
  f.contacts = static_cast<int>(contacts.size());
  if (contacts.size() < 3) return f;
  double zz = 0, zz2 = 0;
  Eigen::Matrix2d h = Eigen::Matrix2d::Zero(), sx = Eigen::Matrix2d::Zero(), sy = Eigen::Matrix2d::Zero();
  Eigen::Vector2d hb = Eigen::Vector2d::Zero(), sxb = Eigen::Vector2d::Zero(), syb = Eigen::Vector2d::Zero();
  double wz = 0, wz2 = 0;
  for (const auto& c : contacts) {
    zz += c.v_out.z() * c.v_in.z();
    zz2 += c.v_in.z() * c.v_in.z();
    const Eigen::Vector2d rx(c.v_in.x(), c.w_in.y()), ry(c.v_in.y(), -c.w_in.x());
    h += rx * rx.transpose() + ry * ry.transpose();
    hb += rx * c.v_out.x() + ry * c.v_out.y();
    const Eigen::Vector2d qx(c.w_in.x(), c.v_in.y()), qy(c.w_in.y(), c.v_in.x());
    sx += qx * qx.transpose();
    sxb += qx * c.w_out.x();
    sy += qy * qy.transpose();
    syb += qy * c.w_out.y();
    wz += c.w_out.z() * c.w_in.z();
    wz2 += c.w_in.z() * c.w_in.z();
  }
  Eigen::Vector2d ab, gx, gy;
  if (!(zz2 > 0) || !solve_ls<2>(h, hb, &ab)) return f;
  f.restitution = -zz / zz2;
  f.tangential = ab(0);
  f.spin_to_v = ab(1);
  // Spin rows: with spin-free contacts the spin columns are singular; keep what can be fitted.
  f.spin_keep = Eigen::Vector3d(0.53, 0.6, 0.9);  // ball_bounce.h defaults where not identifiable
  f.vy_to_wx = -26.0;
  f.vx_to_wy = 25.0;
  if (solve_ls<2>(sx, sxb, &gx)) {
    f.spin_keep.x() = gx(0);
    f.vy_to_wx = gx(1);
  }
  if (solve_ls<2>(sy, syb, &gy)) {
    f.spin_keep.y() = gy(0);
    f.vx_to_wy = gy(1);
  }
  if (wz2 > 1e-9) f.spin_keep.z() = wz / wz2;
  double sv = 0, sw = 0;
  for (const auto& c : contacts) {
    const Eigen::Vector3d v(f.tangential * c.v_in.x() + f.spin_to_v * c.w_in.y(),
                            f.tangential * c.v_in.y() - f.spin_to_v * c.w_in.x(), -f.restitution * c.v_in.z());
    const Eigen::Vector3d w(f.spin_keep.x() * c.w_in.x() + f.vy_to_wx * c.v_in.y(),
                            f.spin_keep.y() * c.w_in.y() + f.vx_to_wy * c.v_in.x(), f.spin_keep.z() * c.w_in.z());
    sv += (v - c.v_out).squaredNorm();
    sw += (w - c.w_out).squaredNorm();
  }
  f.rms_velocity = std::sqrt(sv / (3.0 * static_cast<double>(contacts.size())));
  f.rms_spin = std::sqrt(sw / (3.0 * static_cast<double>(contacts.size())));
  f.valid = std::isfinite(f.restitution) && std::isfinite(f.tangential) && std::isfinite(f.spin_to_v);
  return f;
}

FrictionFit fit_friction_bounce(std::span<const Contact> contacts, double radius, double inertia_factor) {
  FrictionFit f;
  f.contacts = static_cast<int>(contacts.size());
  if (contacts.size() < 3) return f;
  // e_i = e0 - slope |vz|.
  Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
  Eigen::Vector2d atb = Eigen::Vector2d::Zero();
  for (const auto& c : contacts) {
    if (!(c.v_in.z() < 0)) continue;
    const double e = -c.v_out.z() / c.v_in.z();
    const Eigen::Vector2d row(1.0, -std::abs(c.v_in.z()));
    ata += row * row.transpose();
    atb += row * e;
  }
  Eigen::Vector2d es;
  if (!solve_ls<2>(ata, atb, &es)) {  // all impact speeds alike: a constant e
    if (!(ata(0, 0) > 0)) return f;
    es = Eigen::Vector2d(atb(0) / ata(0, 0), 0.0);
  }
  f.restitution = es(0);
  f.restitution_slope = std::max(0.0, es(1));
  if (es(1) < 0) f.restitution = atb(0) / ata(0, 0);  // e rising with speed is not physical: constant
  domain::FrictionBounceOptions o;
  o.restitution = std::clamp(f.restitution, 0.0, 1.2);
  o.restitution_slope = f.restitution_slope;
  o.radius = radius;
  o.inertia_factor = inertia_factor;
  auto cost = [&](double mu, double* sv, double* sw, int* sliding) {
    o.friction = mu;
    double c2 = 0;
    if (sv) *sv = 0;
    if (sw) *sw = 0;
    if (sliding) *sliding = 0;
    for (const auto& c : contacts) {
      domain::BallState b;
      b.velocity = c.v_in;
      b.spin = c.w_in;
      const auto r = domain::friction_bounce(b, o);
      const Eigen::Vector2d dv = (r.after.velocity - c.v_out).head<2>();
      const Eigen::Vector2d dw = radius * (r.after.spin - c.w_out).head<2>();
      c2 += dv.squaredNorm() + dw.squaredNorm();
      if (sv) *sv += (r.after.velocity - c.v_out).squaredNorm();
      if (sw) *sw += (r.after.spin - c.w_out).squaredNorm();
      if (sliding) *sliding += r.sliding;
    }
    return c2;
  };
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 1000; ++i) {
    const double mu = i * 0.001;
    const double c = cost(mu, nullptr, nullptr, nullptr);
    if (c < best) {
      best = c;
      f.friction = mu;
    }
  }
  double sv = 0, sw = 0;
  cost(f.friction, &sv, &sw, &f.sliding);
  const double n = 3.0 * static_cast<double>(contacts.size());
  f.rms_velocity = std::sqrt(sv / n);
  f.rms_spin = std::sqrt(sw / n);
  f.valid = std::isfinite(best);
  return f;
}

}  // namespace topspin::eval
