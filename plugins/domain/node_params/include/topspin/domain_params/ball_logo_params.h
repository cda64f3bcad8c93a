// The ball's logo (topspin/domain/ball_logo.h) as node parameters: logo_angular_radius and
// logo_key_half_width. The spin camera draws this logo; the logo methods look for it.
#pragma once

#include <stdexcept>
#include <string>

#include <topspin/node.h>

#include "topspin/domain/ball_logo.h"

namespace topspin::domain_params {

inline void add_ball_logo_params(NodeSpec& spec) {
  const domain::BallLogo d;
  spec.param(ParamSpec::real("logo_angular_radius", d.angular_radius)
                 .unit("rad")
                 .range(0.02, 1.4)
                 .doc("Radius of the ball's printed logo as an angle on the ball (print radius / ball radius)."))
      .param(ParamSpec::real("logo_key_half_width", d.key_half_width)
                 .unit("rad")
                 .range(0, 1.3)
                 .doc("Half width of the light key stripe from the logo's centre to its rim (0: a plain disc)."));
  spec.rule([](const Params& p) {
    domain::BallLogo logo;
    logo.angular_radius = p.real("logo_angular_radius");
    logo.key_half_width = p.real("logo_key_half_width");
    if (const std::string why = logo.validate(); !why.empty())
      throw std::invalid_argument("parameters 'logo_angular_radius' and 'logo_key_half_width': " + why);
  });
}

// Throws std::invalid_argument naming the node when the two do not fit together.
inline domain::BallLogo ball_logo_from_params(const Params& p, const std::string& node) {
  domain::BallLogo logo;
  logo.angular_radius = p.real("logo_angular_radius");
  logo.key_half_width = p.real("logo_key_half_width");
  if (const std::string why = logo.validate(); !why.empty()) throw std::invalid_argument(node + ": " + why);
  return logo;
}

}  // namespace topspin::domain_params
