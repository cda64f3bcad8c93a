// Static lab scene, per-frame dynamic scene and shading (see lab_scene.h).
#include "topspin/vision/render/lab_scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace topspin::vision::render {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;
using Eigen::Vector3i;

// Palette indices of the static materials.
enum StaticMaterial : int {
  kTableTop = 0,  // procedural: blue with white lines
  kTableSide,
  kUndercarriage,
  kNet,
  kNetTape,
  kFloor,
  kWall,
  kPedestal,
  kShirt,
  kSkin,
  kTrousers,
  kMaterialCount
};

void check_device(RTCDevice device, const char* what) {
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    throw std::runtime_error(std::string("Embree error ") + std::to_string(static_cast<int>(err)) +
                             " in " + what);
  }
}

struct MeshBuilder {
  std::vector<Vector3f> v;
  std::vector<Vector3i> t;
  std::vector<int> m;
  int vertex(const Vector3d& p) {
    v.push_back(p.cast<float>());
    return static_cast<int>(v.size()) - 1;
  }
  void quad(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d, int mat) {
    const int i0 = vertex(a), i1 = vertex(b), i2 = vertex(c), i3 = vertex(d);
    t.emplace_back(i0, i1, i2);
    t.emplace_back(i0, i2, i3);
    m.push_back(mat);
    m.push_back(mat);
  }
  // Axis-aligned box given by min/max corners; top face material may differ.
  void box(const Vector3d& lo, const Vector3d& hi, int mat, int top_mat = -1) {
    oriented_box(Eigen::Isometry3d(Eigen::Translation3d((lo + hi) / 2)), (hi - lo) / 2, mat,
                 top_mat < 0 ? mat : top_mat);
  }
  void oriented_box(const Eigen::Isometry3d& pose, const Vector3d& h, int mat, int top_mat) {
    auto c = [&](double sx, double sy, double sz) {
      return Vector3d(pose * Vector3d(sx * h.x(), sy * h.y(), sz * h.z()));
    };
    quad(c(-1, -1, 1), c(1, -1, 1), c(1, 1, 1), c(-1, 1, 1), top_mat);     // +z
    quad(c(-1, -1, -1), c(-1, 1, -1), c(1, 1, -1), c(1, -1, -1), mat);     // -z
    quad(c(1, -1, -1), c(1, 1, -1), c(1, 1, 1), c(1, -1, 1), mat);         // +x
    quad(c(-1, -1, -1), c(-1, -1, 1), c(-1, 1, 1), c(-1, 1, -1), mat);     // -x
    quad(c(-1, 1, -1), c(-1, 1, 1), c(1, 1, 1), c(1, 1, -1), mat);         // +y
    quad(c(-1, -1, -1), c(1, -1, -1), c(1, -1, 1), c(-1, -1, 1), mat);     // -y
  }
  void sphere(const Vector3d& c, double r, int mat, int segments = 16, int rings = 8) {
    const int base = static_cast<int>(v.size());
    for (int i = 0; i <= rings; ++i) {
      const double th = M_PI * i / rings;
      for (int j = 0; j < segments; ++j) {
        const double ph = 2 * M_PI * j / segments;
        vertex(c + r * Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
      }
    }
    for (int i = 0; i < rings; ++i) {
      for (int j = 0; j < segments; ++j) {
        const int a = base + i * segments + j, b = base + i * segments + (j + 1) % segments;
        const int c2 = a + segments, d = b + segments;
        t.emplace_back(a, c2, d);
        t.emplace_back(a, d, b);
        m.push_back(mat);
        m.push_back(mat);
      }
    }
  }
};

// Embree filter for the net: keeps hits on threads, rejects hits in the holes of the mesh.
void net_filter(const RTCFilterFunctionNArguments* args) {
  const auto* net = static_cast<const detail::NetFilterData*>(args->geometryUserPtr);
  for (unsigned int i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const float t = RTCRayN_tfar(args->ray, args->N, i);
    const double y = RTCRayN_org_y(args->ray, args->N, i) + t * RTCRayN_dir_y(args->ray, args->N, i);
    const double z = RTCRayN_org_z(args->ray, args->N, i) + t * RTCRayN_dir_z(args->ray, args->N, i);
    const double fy = std::fmod(y - net->y0, net->pitch);
    const double fz = std::fmod(z, net->pitch);
    const bool thread = (fy >= 0 && fy < net->thread) || (fz >= 0 && fz < net->thread);
    if (!thread) args->valid[i] = 0;
  }
}

RTCRayHit make_rayhit(const Vector3f& org, const Vector3f& dir, float tnear, float tfar) {
  RTCRayHit rh;
  rh.ray.org_x = org.x();
  rh.ray.org_y = org.y();
  rh.ray.org_z = org.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

RTCRay make_ray(const Vector3f& org, const Vector3f& dir, float tnear, float tfar) {
  RTCRay r;
  r.org_x = org.x();
  r.org_y = org.y();
  r.org_z = org.z();
  r.dir_x = dir.x();
  r.dir_y = dir.y();
  r.dir_z = dir.z();
  r.tnear = tnear;
  r.tfar = tfar;
  r.time = 0;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
  return r;
}

Vector3f facing_normal(const RTCHit& hit, const Vector3f& dir) {
  Vector3f n(hit.Ng_x, hit.Ng_y, hit.Ng_z);
  const float len = n.norm();
  if (!(len > 0)) return -dir;
  n /= len;
  if (n.dot(dir) > 0) n = -n;
  return n;
}

bool finite3(const Vector3d& v) { return v.allFinite(); }

}  // namespace

// Exact surface normal of a capsule (a, b) at a point near its surface, facing the ray.
Vector3f DynamicScene::capsule_normal(const GeomInfo& g, const Vector3f& p, const Vector3f& dir) {
  const Vector3f ab = g.b - g.a;
  const float len2 = ab.squaredNorm();
  const float s = len2 > 0 ? std::clamp((p - g.a).dot(ab) / len2, 0.0f, 1.0f) : 0.0f;
  Vector3f n = p - (g.a + s * ab);
  const float l = n.norm();
  if (!(l > 0)) return -dir;
  n /= l;
  return n.dot(dir) > 0 ? Vector3f(-n) : n;
}

namespace {

}  // namespace

std::vector<PointLight> LabOptions::default_lights() {
  std::vector<PointLight> lights;
  for (double x : {0.35, 1.37, 2.39}) {
    for (double y : {-0.65, 0.65}) lights.push_back({Vector3d(x, y, 1.8), 1.0});
  }
  return lights;
}

std::string LabOptions::validate() const {
  auto albedo_ok = [](const Vector3f& a) { return a.allFinite() && a.minCoeff() >= 0 && a.maxCoeff() <= 1; };
  for (const Vector3f* a : {&table_top_albedo, &line_albedo, &table_side_albedo, &undercarriage_albedo,
                            &net_albedo, &net_tape_albedo, &floor_albedo, &wall_albedo}) {
    if (!albedo_ok(*a)) return "albedo values must be finite and in [0, 1]";
  }
  if (!(edge_line_width >= 0) || !(centre_line_width >= 0) || !(table_thickness > 0) ||
      !(net_mesh_pitch > 0) || !(net_thread_width >= 0) || !(net_tape_height >= 0) ||
      (table.has_net() && net_tape_height > table.net_height)) {
    return "line widths, thicknesses and net sizes must be finite and >= 0 (pitch > 0)";
  }
  if (!(room_x_min < -0.5) || !(room_x_max > table.length + 0.5) || !(room_half_width > table.half_width() + 0.5) ||
      !(ceiling_z > table.net_height)) {
    return "the room must enclose the table";
  }
  if (lights.size() > 32) return "at most 32 lights";
  for (const auto& l : lights) {
    if (!l.position.allFinite() || !std::isfinite(l.intensity) || l.intensity < 0) {
      return "lights must have finite positions and intensities >= 0";
    }
  }
  if (!std::isfinite(ambient) || ambient < 0 || !std::isfinite(gain) || gain <= 0 ||
      !std::isfinite(gamma) || gamma <= 0) {
    return "ambient must be >= 0, gain and gamma > 0";
  }
  if (!pedestal_center.allFinite() || !pedestal_half_extents.allFinite() || !player_position.allFinite()) {
    return "pedestal and player positions must be finite";
  }
  return {};
}

LabScene::LabScene(LabOptions options) : options_(std::move(options)) {
  if (std::string problem = options_.validate(); !problem.empty()) {
    throw std::invalid_argument("LabScene: " + problem);
  }
  device_ = rtcNewDevice("threads=1");
  if (!device_) throw std::runtime_error("LabScene: rtcNewDevice failed");
  scene_ = rtcNewScene(device_);
  check_device(device_, "rtcNewScene");

  const LabOptions& o = options_;
  const auto& tg = o.table;
  palette_.assign(kMaterialCount, Vector3f::Zero());
  palette_[kTableTop] = o.table_top_albedo;
  palette_[kTableSide] = o.table_side_albedo;
  palette_[kUndercarriage] = o.undercarriage_albedo;
  palette_[kNet] = o.net_albedo;
  palette_[kNetTape] = o.net_tape_albedo;
  palette_[kFloor] = o.floor_albedo;
  palette_[kWall] = o.wall_albedo;
  palette_[kPedestal] = albedo::robot_dark();
  palette_[kShirt] = albedo::shirt();
  palette_[kSkin] = albedo::skin();
  palette_[kTrousers] = Vector3f(0.03f, 0.03f, 0.04f);

  const double floor_z = -tg.surface_height;
  const double hw = tg.half_width();
  MeshBuilder mb;
  // Table top slab: the top face is the procedural playing surface.
  mb.box(Vector3d(0, -hw, -o.table_thickness), Vector3d(tg.length, hw, 0), kTableSide, kTableTop);
  // Undercarriage and legs.
  mb.box(Vector3d(0.15, -hw + 0.1, -o.table_thickness - 0.06), Vector3d(tg.length - 0.15, hw - 0.1, -o.table_thickness),
         kUndercarriage);
  for (double x : {0.25, tg.length - 0.25}) {
    for (double y : {-hw + 0.2, hw - 0.2}) {
      mb.box(Vector3d(x - 0.03, y - 0.03, floor_z), Vector3d(x + 0.03, y + 0.03, -o.table_thickness - 0.06),
             kUndercarriage);
    }
  }
  // Net posts and tape (opaque); a table without a net has neither.
  const double net_half = hw + tg.net_overhang;
  const double tape_bottom = tg.net_height - o.net_tape_height;
  if (tg.has_net()) {
    for (double s : {-1.0, 1.0}) {
      mb.box(Vector3d(tg.net_x - 0.012, s * net_half - 0.012, -0.04),
             Vector3d(tg.net_x + 0.012, s * net_half + 0.012, tg.net_height + 0.005), kUndercarriage);
    }
    mb.quad(Vector3d(tg.net_x, -net_half, tape_bottom), Vector3d(tg.net_x, net_half, tape_bottom),
            Vector3d(tg.net_x, net_half, tg.net_height), Vector3d(tg.net_x, -net_half, tg.net_height), kNetTape);
  }
  // Room: floor, walls, ceiling.
  const double x0 = o.room_x_min, x1 = o.room_x_max, y1 = o.room_half_width, zc = o.ceiling_z;
  mb.quad(Vector3d(x0, -y1, floor_z), Vector3d(x1, -y1, floor_z), Vector3d(x1, y1, floor_z), Vector3d(x0, y1, floor_z), kFloor);
  mb.quad(Vector3d(x0, -y1, zc), Vector3d(x0, y1, zc), Vector3d(x1, y1, zc), Vector3d(x1, -y1, zc), kWall);
  mb.quad(Vector3d(x0, -y1, floor_z), Vector3d(x0, y1, floor_z), Vector3d(x0, y1, zc), Vector3d(x0, -y1, zc), kWall);
  mb.quad(Vector3d(x1, -y1, floor_z), Vector3d(x1, -y1, zc), Vector3d(x1, y1, zc), Vector3d(x1, y1, floor_z), kWall);
  mb.quad(Vector3d(x0, -y1, floor_z), Vector3d(x0, -y1, zc), Vector3d(x1, -y1, zc), Vector3d(x1, -y1, floor_z), kWall);
  mb.quad(Vector3d(x0, y1, floor_z), Vector3d(x1, y1, floor_z), Vector3d(x1, y1, zc), Vector3d(x0, y1, zc), kWall);
  if (o.robot_pedestal) {
    mb.box(o.pedestal_center - o.pedestal_half_extents, o.pedestal_center + o.pedestal_half_extents, kPedestal);
  }
  if (o.player_body) {
    const Vector3d p = o.player_position;
    mb.box(Vector3d(p.x() - 0.11, p.y() - 0.17, floor_z), Vector3d(p.x() + 0.11, p.y() + 0.17, floor_z + 0.85), kTrousers);
    mb.box(Vector3d(p.x() - 0.12, p.y() - 0.2, floor_z + 0.85), Vector3d(p.x() + 0.12, p.y() + 0.2, floor_z + 1.45), kShirt);
    mb.sphere(Vector3d(p.x(), p.y(), floor_z + 1.6), 0.1, kSkin);
  }
  add_mesh(mb.v, mb.t, mb.m, false);

  // The net mesh below the tape, with the hole filter.
  if (tg.has_net() && tape_bottom > 0) {
    MeshBuilder net;
    net.quad(Vector3d(tg.net_x, -net_half, 0), Vector3d(tg.net_x, net_half, 0), Vector3d(tg.net_x, net_half, tape_bottom),
             Vector3d(tg.net_x, -net_half, tape_bottom), kNet);
    net_ = std::make_unique<detail::NetFilterData>(detail::NetFilterData{o.net_mesh_pitch, o.net_thread_width, -net_half});
    add_mesh(net.v, net.t, net.m, true);
  }

  rtcCommitScene(scene_);
  check_device(device_, "rtcCommitScene (static lab)");
}

void LabScene::add_mesh(const std::vector<Vector3f>& vertices, const std::vector<Vector3i>& triangles,
                        const std::vector<int>& materials, bool is_net) {
  RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), triangles.size()));
  check_device(device_, "rtcSetNewGeometryBuffer");
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    vb[3 * i] = vertices[i].x();
    vb[3 * i + 1] = vertices[i].y();
    vb[3 * i + 2] = vertices[i].z();
  }
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    ib[3 * i] = triangles[i].x();
    ib[3 * i + 1] = triangles[i].y();
    ib[3 * i + 2] = triangles[i].z();
  }
  if (is_net) {
    rtcSetGeometryUserData(g, net_.get());
    rtcSetGeometryIntersectFilterFunction(g, net_filter);
    rtcSetGeometryOccludedFilterFunction(g, net_filter);
  }
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(scene_, g);
  rtcReleaseGeometry(g);
  check_device(device_, "rtcAttachGeometry");
  if (meshes_.size() <= id) meshes_.resize(id + 1);
  meshes_[id].materials = materials;
  triangle_count_ += static_cast<int>(triangles.size());
}

LabScene::~LabScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

Vector3f LabScene::surface_albedo(int material, const Vector3f& p) const {
  if (material != kTableTop) return palette_[material];
  const auto& tg = options_.table;
  const double x = p.x(), y = p.y();
  const double e = options_.edge_line_width;
  const bool edge = x <= e || x >= tg.length - e || y <= -tg.half_width() + e || y >= tg.half_width() - e;
  const bool centre = std::abs(y) <= options_.centre_line_width / 2;
  return (edge || centre) ? options_.line_albedo : options_.table_top_albedo;
}

SurfaceHit LabScene::intersect(const Vector3f& org, const Vector3f& dir, float tnear, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = make_rayhit(org, dir, tnear, tfar);
  rtcIntersect1(scene_, &ctx, &rh);
  SurfaceHit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.hit = true;
  h.t = rh.ray.tfar;
  h.normal = facing_normal(rh.hit, dir);
  const Vector3f p = org + h.t * dir;
  h.albedo = surface_albedo(meshes_[rh.hit.geomID].materials[rh.hit.primID], p);
  return h;
}

bool LabScene::occluded(const Vector3f& org, const Vector3f& dir, float tnear, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r = make_ray(org, dir, tnear, tfar);
  rtcOccluded1(scene_, &ctx, &r);
  return r.tfar < 0;  // Embree sets tfar = -inf on occlusion
}

std::uint32_t LabScene::light_visibility(const Vector3f& p, const Vector3f& n) const {
  std::uint32_t mask = 0;
  for (std::size_t k = 0; k < options_.lights.size(); ++k) {
    Vector3f l = options_.lights[k].position.cast<float>() - p;
    const float d = l.norm();
    if (!(d > 0)) continue;
    l /= d;
    if (n.dot(l) <= 0) continue;
    if (!occluded(p, l, 1e-4f, d - 1e-3f)) mask |= 1u << k;
  }
  return mask;
}

Vector3f LabScene::shade_visible(const Vector3f& p, const Vector3f& n, const Vector3f& albedo,
                                 std::uint32_t visible) const {
  float irradiance = static_cast<float>(options_.ambient);
  for (std::size_t k = 0; k < options_.lights.size(); ++k) {
    if (!(visible & (1u << k))) continue;
    const auto& light = options_.lights[k];
    Vector3f l = light.position.cast<float>() - p;
    const float d2 = l.squaredNorm();
    if (!(d2 > 0)) continue;
    l /= std::sqrt(d2);
    const float cos_theta = n.dot(l);
    if (cos_theta <= 0) continue;
    irradiance += static_cast<float>(light.intensity) * cos_theta / d2;
  }
  return albedo * irradiance;
}

Vector3f LabScene::shade(const Vector3f& p, const Vector3f& n, const Vector3f& albedo, bool shadows) const {
  float irradiance = static_cast<float>(options_.ambient);
  for (const auto& light : options_.lights) {
    Vector3f l = light.position.cast<float>() - p;
    const float d2 = l.squaredNorm();
    if (!(d2 > 0)) continue;
    const float d = std::sqrt(d2);
    l /= d;
    const float cos_theta = n.dot(l);
    if (cos_theta <= 0) continue;
    if (shadows && occluded(p, l, 1e-4f, d - 1e-3f)) continue;
    irradiance += static_cast<float>(light.intensity) * cos_theta / d2;
  }
  return albedo * irradiance;
}

// ---------------------------------------------------------------------------------------------
// Dynamic scene.

const char* to_string(ObjectGroup group) {
  switch (group) {
    case ObjectGroup::kNone: return "none";
    case ObjectGroup::kRobot: return "robot";
    case ObjectGroup::kPlayer: return "player";
    case ObjectGroup::kOther: return "other";
  }
  return "unknown";
}

std::string SceneObjects::validate() const {
  auto albedo_ok = [](const Vector3f& a) { return a.allFinite() && a.minCoeff() >= 0 && a.maxCoeff() <= 1; };
  if (ball) {
    if (!finite3(ball->position) || !finite3(ball->velocity) || !std::isfinite(ball->time_s)) {
      return "ball: position, velocity and time must be finite";
    }
    if (!(ball->radius > 0) || !std::isfinite(ball->radius)) return "ball: radius must be finite and > 0";
    if (!albedo_ok(ball->albedo)) return "ball: albedo must be in [0, 1]";
    if (ball->logo) {
      if (const std::string why = ball->logo->validate(); !why.empty()) return "ball: " + why;
      if (!albedo_ok(ball->logo_albedo)) return "ball: logo albedo must be in [0, 1]";
      if (!ball->orientation.coeffs().allFinite() || std::abs(ball->orientation.norm() - 1.0) > 1e-6)
        return "ball: orientation must be a unit quaternion";
      if (!finite3(ball->angular_velocity)) return "ball: angular velocity must be finite";
    }
  }
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const auto& c = capsules[i];
    if (!finite3(c.a) || !finite3(c.b) || !(c.radius > 0) || !std::isfinite(c.radius) || !albedo_ok(c.albedo)) {
      return "capsules[" + std::to_string(i) + "]: end points must be finite, radius > 0, albedo in [0, 1]";
    }
  }
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const auto& b = boxes[i];
    if (!b.pose.matrix().allFinite() || !finite3(b.half_extents) || !(b.half_extents.minCoeff() > 0) ||
        !albedo_ok(b.albedo)) {
      return "boxes[" + std::to_string(i) + "]: pose must be finite, half extents > 0, albedo in [0, 1]";
    }
  }
  for (std::size_t i = 0; i < rackets.size(); ++i) {
    const auto& r = rackets[i];
    if (!r.pose.matrix().allFinite() || !(r.blade_radius > 0) || !(r.blade_thickness > 0) ||
        !(r.handle_length >= 0) || !(r.handle_width > 0) || !(r.handle_thickness > 0) ||
        !albedo_ok(r.red) || !albedo_ok(r.black) || !albedo_ok(r.handle)) {
      return "rackets[" + std::to_string(i) + "]: pose must be finite, sizes > 0, albedo in [0, 1]";
    }
  }
  return {};
}

namespace {

// 8 corners and 12 edge midpoints of the oriented box pose * [-h, h].
std::vector<Vector3d> box_points(const Eigen::Isometry3d& pose, const Vector3d& lo, const Vector3d& hi) {
  std::vector<Vector3d> pts;
  pts.reserve(20);
  const double xs[3] = {lo.x(), (lo.x() + hi.x()) / 2, hi.x()};
  const double ys[3] = {lo.y(), (lo.y() + hi.y()) / 2, hi.y()};
  const double zs[3] = {lo.z(), (lo.z() + hi.z()) / 2, hi.z()};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) {
        const int mids = (i == 1) + (j == 1) + (k == 1);
        if (mids <= 1) pts.push_back(pose * Vector3d(xs[i], ys[j], zs[k]));
      }
    }
  }
  return pts;
}

Eigen::Isometry3d frame_along(const Vector3d& a, const Vector3d& b) {
  Vector3d z = b - a;
  const double len = z.norm();
  z = len > 1e-12 ? Vector3d(z / len) : Vector3d::UnitZ();
  const Vector3d helper = std::abs(z.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  const Vector3d x = z.cross(helper).normalized();
  const Vector3d y = z.cross(x);
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.linear().col(0) = x;
  f.linear().col(1) = y;
  f.linear().col(2) = z;
  f.translation() = a;
  return f;
}

}  // namespace

DynamicScene::DynamicScene(const LabScene& lab, SceneObjects objects) : objects_(std::move(objects)) {
  if (std::string problem = objects_.validate(); !problem.empty()) {
    throw std::invalid_argument("DynamicScene: " + problem);
  }
  const bool any = !objects_.capsules.empty() || !objects_.boxes.empty() || !objects_.rackets.empty();
  if (!any) return;
  RTCDevice device = lab.device();
  scene_ = rtcNewScene(device);
  check_device(device, "rtcNewScene (dynamic)");
  auto attach = [&](RTCGeometry g, GeomInfo info) {
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(scene_, g);
    rtcReleaseGeometry(g);
    if (geoms_.size() <= id) geoms_.resize(id + 1);
    geoms_[id] = std::move(info);
  };
  auto add_triangles = [&](const MeshBuilder& mb, GeomInfo info) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), mb.v.size()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), mb.t.size()));
    check_device(device, "mesh buffers");
    for (std::size_t i = 0; i < mb.v.size(); ++i) {
      vb[3 * i] = mb.v[i].x();
      vb[3 * i + 1] = mb.v[i].y();
      vb[3 * i + 2] = mb.v[i].z();
    }
    for (std::size_t i = 0; i < mb.t.size(); ++i) {
      ib[3 * i] = mb.t[i].x();
      ib[3 * i + 1] = mb.t[i].y();
      ib[3 * i + 2] = mb.t[i].z();
    }
    attach(g, std::move(info));
  };
  // Capsules: triangle meshes (a 12-sided cylinder with hemispherical caps of 3 rings,
  // area-preserving radius) with the exact capsule normal at the hit point for shading. (Embree's
  // round linear curves are exact but 3-4x slower per ray here.)
  for (const Capsule& c : objects_.capsules) {
    constexpr int kSegments = 12, kRings = 3;
    const double rv = c.radius * std::sqrt((2 * M_PI / kSegments) / std::sin(2 * M_PI / kSegments));
    const Eigen::Isometry3d f = frame_along(c.a, c.b);
    const double len = (c.b - c.a).norm();
    MeshBuilder mb;
    // Rings from the bottom pole (-z) over the cylinder to the top pole.
    std::vector<std::pair<double, double>> rings;  // (z, ring radius)
    for (int i = kRings; i >= 1; --i) {
      const double th = M_PI / 2 * i / (kRings + 1);  // from the pole towards the equator
      rings.emplace_back(-rv * std::cos(th), rv * std::sin(th));
    }
    rings.emplace_back(0.0, rv);
    rings.emplace_back(len, rv);
    for (int i = 1; i <= kRings; ++i) {
      const double th = M_PI / 2 * (kRings + 1 - i) / (kRings + 1);
      rings.emplace_back(len + rv * std::cos(th), rv * std::sin(th));
    }
    const int bottom = mb.vertex(f * Vector3d(0, 0, -rv));
    std::vector<int> first;
    for (const auto& [z, rr] : rings) {
      first.push_back(static_cast<int>(mb.v.size()));
      for (int j = 0; j < kSegments; ++j) {
        const double ph = 2 * M_PI * j / kSegments;
        mb.vertex(f * Vector3d(rr * std::cos(ph), rr * std::sin(ph), z));
      }
    }
    const int top = mb.vertex(f * Vector3d(0, 0, len + rv));
    for (int j = 0; j < kSegments; ++j) {
      const int j1 = (j + 1) % kSegments;
      mb.t.emplace_back(bottom, first.front() + j1, first.front() + j);
      mb.t.emplace_back(top, first.back() + j, first.back() + j1);
      for (std::size_t k = 0; k + 1 < first.size(); ++k) {
        mb.t.emplace_back(first[k] + j, first[k] + j1, first[k + 1] + j1);
        mb.t.emplace_back(first[k] + j, first[k + 1] + j1, first[k + 1] + j);
      }
    }
    mb.m.assign(mb.t.size(), 0);
    GeomInfo info{{c.albedo}, c.group};
    info.capsule = true;
    info.a = c.a.cast<float>();
    info.b = c.b.cast<float>();
    add_triangles(mb, std::move(info));
    keys_.push_back({0, c.a.x(), c.a.y(), c.a.z(), c.b.x(), c.b.y(), c.b.z(), c.radius, c.albedo.x(), c.albedo.y(),
                     c.albedo.z(), static_cast<double>(c.group)});
    const double rb = rv / std::cos(M_PI / kSegments);  // the mesh lies inside this radius
    bounds_.push_back(box_points(f, Vector3d(-rb, -rb, -rv), Vector3d(rb, rb, len + rv)));
  }
  for (const Box& b : objects_.boxes) {
    MeshBuilder mb;
    mb.oriented_box(b.pose, b.half_extents, 0, 0);
    add_triangles(mb, GeomInfo{std::vector<Vector3f>(mb.t.size(), b.albedo), b.group});
    std::vector<double> key{1};
    key.insert(key.end(), b.pose.matrix().data(), b.pose.matrix().data() + 16);
    key.insert(key.end(), {b.half_extents.x(), b.half_extents.y(), b.half_extents.z(), b.albedo.x(), b.albedo.y(),
                           b.albedo.z(), static_cast<double>(b.group)});
    keys_.push_back(std::move(key));
    bounds_.push_back(box_points(b.pose, -b.half_extents, b.half_extents));
  }
  for (const Racket& r : objects_.rackets) {
    // Blade: a 24-sided prism, red on +z, black on -z, wooden rim; handle: a box along -y.
    MeshBuilder mb;
    constexpr int kSides = 24;
    const double h = r.blade_thickness / 2;
    std::vector<int> top, bottom;
    const int ct = mb.vertex(r.pose * Vector3d(0, 0, h));
    const int cb = mb.vertex(r.pose * Vector3d(0, 0, -h));
    for (int i = 0; i < kSides; ++i) {
      const double a = 2 * M_PI * i / kSides;
      // Circumscribed polygon, so the blade covers the full disc.
      const double rr = r.blade_radius / std::cos(M_PI / kSides);
      top.push_back(mb.vertex(r.pose * Vector3d(rr * std::cos(a), rr * std::sin(a), h)));
      bottom.push_back(mb.vertex(r.pose * Vector3d(rr * std::cos(a), rr * std::sin(a), -h)));
    }
    std::vector<Vector3f> colours;
    for (int i = 0; i < kSides; ++i) {
      const int j = (i + 1) % kSides;
      mb.t.emplace_back(ct, top[i], top[j]);
      colours.push_back(r.red);
      mb.t.emplace_back(cb, bottom[j], bottom[i]);
      colours.push_back(r.black);
      mb.t.emplace_back(top[i], bottom[i], bottom[j]);
      colours.push_back(r.handle);
      mb.t.emplace_back(top[i], bottom[j], top[j]);
      colours.push_back(r.handle);
    }
    mb.m.assign(mb.t.size(), 0);
    Eigen::Isometry3d hp = r.pose * Eigen::Translation3d(0, -r.blade_radius - r.handle_length / 2 + 0.01, 0);
    mb.oriented_box(hp, Vector3d(r.handle_width / 2, r.handle_length / 2 + 0.01, r.handle_thickness / 2), 0, 0);
    colours.resize(mb.t.size(), r.handle);
    add_triangles(mb, GeomInfo{colours, r.group});
    std::vector<double> key{2};
    key.insert(key.end(), r.pose.matrix().data(), r.pose.matrix().data() + 16);
    key.insert(key.end(), {r.blade_radius, r.blade_thickness, r.handle_length, r.handle_width, r.handle_thickness,
                           r.red.x(), r.red.y(), r.red.z(), r.black.x(), r.black.y(), r.black.z(), r.handle.x(),
                           r.handle.y(), r.handle.z(), static_cast<double>(r.group)});
    keys_.push_back(std::move(key));
    const double zt = std::max(h, r.handle_thickness / 2);
    const double rr = r.blade_radius / std::cos(M_PI / kSides);
    bounds_.push_back(box_points(r.pose, Vector3d(-rr, -rr - r.handle_length - 0.01, -zt), Vector3d(rr, rr, zt)));
  }
  rtcCommitScene(scene_);
  check_device(device, "rtcCommitScene (dynamic)");
}

DynamicScene::~DynamicScene() {
  if (scene_) rtcReleaseScene(scene_);
}

SurfaceHit DynamicScene::intersect(const Vector3f& org, const Vector3f& dir, float tnear, float tfar) const {
  SurfaceHit h;
  if (!scene_) return h;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = make_rayhit(org, dir, tnear, tfar);
  rtcIntersect1(scene_, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  const GeomInfo& g = geoms_[rh.hit.geomID];
  h.hit = true;
  h.t = rh.ray.tfar;
  h.normal = g.capsule ? capsule_normal(g, org + h.t * dir, dir) : facing_normal(rh.hit, dir);
  h.albedo = g.albedo.size() == 1 ? g.albedo[0] : g.albedo[std::min<std::size_t>(rh.hit.primID, g.albedo.size() - 1)];
  h.group = g.group;
  return h;
}

void DynamicScene::intersect16(const Vector3f& org, const Vector3f* dirs, const float* tfar, const int* valid,
                               SurfaceHit* hits) const {
  for (int i = 0; i < 16; ++i) hits[i] = SurfaceHit{};
  if (!scene_) return;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int mask[16];
  for (int i = 0; i < 16; ++i) {
    mask[i] = valid[i] ? -1 : 0;
    const Vector3f& d = valid[i] ? dirs[i] : dirs[0];
    rh.ray.org_x[i] = org.x();
    rh.ray.org_y[i] = org.y();
    rh.ray.org_z[i] = org.z();
    rh.ray.dir_x[i] = d.x();
    rh.ray.dir_y[i] = d.y();
    rh.ray.dir_z[i] = d.z();
    rh.ray.tnear[i] = 0;
    rh.ray.tfar[i] = valid[i] ? tfar[i] : 0;
    rh.ray.time[i] = 0;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = i;
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(mask, scene_, &ctx, &rh);
  for (int i = 0; i < 16; ++i) {
    if (!valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
    const GeomInfo& g = geoms_[rh.hit.geomID[i]];
    SurfaceHit& h = hits[i];
    h.hit = true;
    h.t = rh.ray.tfar[i];
    RTCHit one;
    one.Ng_x = rh.hit.Ng_x[i];
    one.Ng_y = rh.hit.Ng_y[i];
    one.Ng_z = rh.hit.Ng_z[i];
    h.normal = g.capsule ? capsule_normal(g, org + h.t * dirs[i], dirs[i]) : facing_normal(one, dirs[i]);
    const unsigned prim = rh.hit.primID[i];
    h.albedo = g.albedo.size() == 1 ? g.albedo[0] : g.albedo[std::min<std::size_t>(prim, g.albedo.size() - 1)];
    h.group = g.group;
  }
}

bool DynamicScene::occluded(const Vector3f& org, const Vector3f& dir, float tnear, float tfar) const {
  if (!scene_) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r = make_ray(org, dir, tnear, tfar);
  rtcOccluded1(scene_, &ctx, &r);
  return r.tfar < 0;
}

}  // namespace topspin::vision::render
