#include "topspin/logo/rendered_logo_set.h"

#include <cmath>
#include <stdexcept>

#include "topspin/vision/render/camera_renderer.h"
#include "topspin/vision/render/lab_scene.h"
#include "topspin/vision/render/scene_objects.h"

namespace topspin::logo {

namespace vr = topspin::vision::render;

LogoTruth logo_truth_in_view(const Eigen::Quaterniond& table_from_view, const Eigen::Quaterniond& table_from_ball) {
  LogoTruth t;
  t.table_from_ball = table_from_ball.normalized();
  t.view_from_ball = (table_from_view.conjugate() * t.table_from_ball).normalized();
  t.logo_view = t.view_from_ball * Eigen::Vector3d::UnitZ();
  t.visible = t.logo_view.z() < 0;
  return t;
}

struct RenderedLogoSet::Impl {
  domain::CameraModel camera;
  std::unique_ptr<vr::LabScene> lab;
  std::unique_ptr<vr::CameraRenderer> renderer;
  std::unique_ptr<BallCropper> cropper;
  std::mt19937_64 rng;
  std::int64_t frame = 0;

  // Renders frame `frame` (exposure from t0) with `ball` (or none) and runs the cropper.
  CropResult shoot(const std::optional<vr::BallObject>& ball, double t0) {
    vr::SceneObjects objects;
    objects.ball = ball;
    vr::DynamicScene dynamic(*lab, objects);
    const vr::RenderedFrame f = renderer->render(dynamic, frame, t0);
    CropResult c = cropper->process(f.image, frame);
    ++frame;
    return c;
  }
};

RenderedLogoSet::RenderedLogoSet(RenderedLogoSetOptions options) : options_(std::move(options)), impl_(new Impl) {
  const domain::CameraRig rig = options_.rig ? *options_.rig : domain::default_camera_rig();
  const domain::CameraModel* cam = rig.find(options_.camera_id);
  if (!cam) throw std::invalid_argument("RenderedLogoSet: no camera '" + options_.camera_id + "' in the rig");
  if (const std::string why = options_.logo.validate(); !why.empty())
    throw std::invalid_argument(std::string("RenderedLogoSet: ") + why);
  impl_->camera = *cam;
  impl_->rng.seed(options_.seed);
  vr::LabOptions lab;
  lab.robot_pedestal = false;
  lab.player_body = false;
  impl_->lab = std::make_unique<vr::LabScene>(lab);
  vr::RenderOptions ro;
  ro.ball_samples_per_axis = options_.ball_samples_per_axis;
  ro.noise.enabled = options_.noise;
  ro.noise.seed = options_.seed;
  ro.threads = options_.threads;
  impl_->renderer = std::make_unique<vr::CameraRenderer>(*impl_->lab, impl_->camera, ro);
  impl_->cropper = std::make_unique<BallCropper>(impl_->camera, options_.cropper);
  impl_->shoot(std::nullopt, 0.0);  // the cropper's background
}

RenderedLogoSet::~RenderedLogoSet() = default;

const domain::CameraModel& RenderedLogoSet::camera() const { return impl_->camera; }

namespace {

Eigen::Quaterniond random_orientation(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.norm() > 1e-9 ? q.normalized() : Eigen::Quaterniond::Identity();
}

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  for (;;) {
    const Eigen::Vector3d v(n(rng), n(rng), n(rng));
    if (v.norm() > 1e-9) return v.normalized();
  }
}

}  // namespace

std::vector<LogoSample> RenderedLogoSet::random_samples(int n) {
  std::vector<LogoSample> out;
  Impl& m = *impl_;
  const domain::CameraModel& cam = m.camera;
  std::uniform_real_distribution<double> u01(0, 1);
  const double margin = options_.cropper.crop_size / 2.0 + 4;
  const double dt = 1.0 / cam.fps, e = cam.exposure_s;
  for (int tries = 0; static_cast<int>(out.size()) < n && tries < 4 * n + 20; ++tries) {
    const Eigen::Vector2d px(margin + u01(m.rng) * (cam.width - 2 * margin),
                             margin + u01(m.rng) * (cam.height - 2 * margin));
    const double z = options_.min_height + u01(m.rng) * (options_.max_height - options_.min_height);
    const Eigen::Vector3d c = cam.camera_center(), ray = cam.ray_in_table(px);
    if (!(std::abs(ray.z()) > 1e-6)) continue;
    const double s = (z - c.z()) / ray.z();
    if (!(s > 0.1)) continue;
    const double speed = options_.min_speed + u01(m.rng) * (options_.max_speed - options_.min_speed);
    const Eigen::Vector3d dir = Eigen::Vector3d(-1.0, 0.6 * (u01(m.rng) - 0.5), 0.6 * (u01(m.rng) - 0.5)).normalized();
    const double t0 = static_cast<double>(m.frame) * dt, mid = t0 + e / 2;
    vr::BallObject ball;
    ball.position = c + s * ray;
    ball.velocity = speed * dir;
    ball.time_s = mid;
    ball.logo = options_.logo;
    ball.orientation = random_orientation(m.rng);
    ball.angular_velocity = random_unit(m.rng) * (u01(m.rng) * options_.max_spin);
    const CropResult crop = m.shoot(ball, t0);
    if (crop.status != CropStatus::kCropped) continue;
    LogoSample sample{crop, logo_truth_in_view(crop.table_from_view, ball.orientation), m.frame - 1};
    sample.truth.spin = ball.angular_velocity;
    sample.truth.position = ball.position;
    sample.truth.time_s = mid;
    out.push_back(std::move(sample));
  }
  return out;
}

std::vector<LogoSample> RenderedLogoSet::pass(const Eigen::Vector3d& start, const Eigen::Vector3d& velocity,
                                              const Eigen::Vector3d& spin, const Eigen::Quaterniond& table_from_ball,
                                              int frames) {
  std::vector<LogoSample> out;
  Impl& m = *impl_;
  const double dt = 1.0 / m.camera.fps, e = m.camera.exposure_s;
  // The pass starts at the next frame slot of this set's clock; its own time runs from 0.
  const double clock0 = static_cast<double>(m.frame) * dt;
  for (int k = 0; k < frames; ++k) {
    const double t0 = clock0 + k * dt, local_mid = k * dt + e / 2;
    vr::BallObject ball;
    ball.position = start + velocity * local_mid;
    ball.velocity = velocity;
    ball.time_s = t0 + e / 2;
    ball.logo = options_.logo;
    ball.orientation = domain::rotate_by_spin(table_from_ball.normalized(), spin, local_mid);
    ball.angular_velocity = spin;
    const CropResult crop = m.shoot(ball, t0);
    if (crop.status != CropStatus::kCropped) continue;
    LogoSample sample{crop, logo_truth_in_view(crop.table_from_view, ball.orientation), m.frame - 1};
    sample.truth.spin = spin;
    sample.truth.position = ball.position;
    sample.truth.time_s = local_mid;
    out.push_back(std::move(sample));
  }
  // An empty frame after the pass, as the spin camera shows one: the background settles.
  m.shoot(std::nullopt, clock0 + frames * dt);
  return out;
}

}  // namespace topspin::logo
