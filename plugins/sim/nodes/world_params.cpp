// The simulated world's physics parameters (see world_params.h).
#include "world_params.h"

#include <cmath>
#include <stdexcept>
#include <topspin/domain_params/table_params.h>

namespace topspin::sim::nodes {

void add_world_physics_params(NodeSpec& spec) {
  add_params<WorldParams>(spec);
  // The simulated world puts the surface at z = 0: a dataset in another frame is moved at its source.
  domain_params::add_table_params(spec, /*surface_z_supported=*/false);
}

WorldOptions world_options_from_params(const Params& p) {
  WorldOptions w = params_as<WorldParams>(p);
  const auto& aero = w.physics.aero;
  if (aero.lift_model == LiftModel::kSaturating && !(aero.lift_a > 0 || aero.lift_b > 0)) {
    throw std::invalid_argument("parameters 'lift_a' and 'lift_b' must not both be 0 (C_L = 1 / (a + b / S))");
  }
  w.scene.table = domain_params::table_from_params(p);
  w.racket_materials.black = w.racket_materials.red;  // one rubber on both faces
  return w;
}

Params params_from_json(const NodeSpec& spec, const Json& json) {
  if (!json.is_object()) throw std::invalid_argument("world parameters: expected a JSON object");
  Params out;
  for (const ParamSpec& ps : spec.params()) {
    const auto it = json.find(ps.name());
    if (it == json.end()) {
      if (!ps.default_value()) throw std::invalid_argument("world parameters: '" + ps.name() + "' missing");
      out.set(ps.name(), *ps.default_value());
      continue;
    }
    const Json& v = *it;
    ParamValue value;
    auto wrong = [&](const char* expected) {
      return std::invalid_argument("world parameters: '" + ps.name() + "' must be " + expected + ", not " + v.dump());
    };
    switch (ps.type()) {
      case ParamType::kBool:
        if (!v.is_boolean()) throw wrong("a boolean");
        value = v.get<bool>();
        break;
      case ParamType::kInt:
        if (!v.is_number_integer()) throw wrong("an integer");
        value = v.get<std::int64_t>();
        break;
      case ParamType::kReal:
        if (!v.is_number()) throw wrong("a number");
        value = v.get<double>();
        break;
      case ParamType::kText:
      case ParamType::kChoice:
      case ParamType::kPath:
        if (!v.is_string()) throw wrong("a string");
        value = v.get<std::string>();
        break;
      case ParamType::kReals: {
        if (!v.is_array()) throw wrong("a list of numbers");
        std::vector<double> xs;
        for (const Json& x : v) {
          if (!x.is_number()) throw wrong("a list of numbers");
          xs.push_back(x.get<double>());
        }
        value = std::move(xs);
        break;
      }
      case ParamType::kTexts: {
        if (!v.is_array()) throw wrong("a list of strings");
        std::vector<std::string> xs;
        for (const Json& x : v) {
          if (!x.is_string()) throw wrong("a list of strings");
          xs.push_back(x.get<std::string>());
        }
        value = std::move(xs);
        break;
      }
    }
    // Paths were checked when the world's graph was validated; a must_exist check here would
    // only repeat it.
    if (ps.type() != ParamType::kPath) {
      if (auto err = ps.check(value)) throw std::invalid_argument("world parameters: " + *err);
    }
    out.set(ps.name(), std::move(value));
  }
  return out;
}

Eigen::Vector3d vector3_param(const Params& params, std::string_view name) {
  const auto& v = params.reals(name);
  if (v.size() != 3) throw std::logic_error("parameter '" + std::string(name) + "' is not a 3-vector");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Eigen::Vector2d vector2_param(const Params& params, std::string_view name) {
  const auto& v = params.reals(name);
  if (v.size() != 2) throw std::logic_error("parameter '" + std::string(name) + "' is not a 2-vector");
  return Eigen::Vector2d(v[0], v[1]);
}

std::vector<Eigen::Vector2d> points_param(const std::vector<double>& flat, const std::string& what) {
  if (flat.size() % 2 != 0) {
    throw std::invalid_argument(what + " must list x, y pairs (an even number of values), not " +
                                std::to_string(flat.size()) + " values");
  }
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i + 1 < flat.size(); i += 2) out.emplace_back(flat[i], flat[i + 1]);
  return out;
}

}  // namespace topspin::sim::nodes
