#include "topspin/sim/contact.h"

namespace topspin::sim {

ContactMaterial table_contact_material() {
  ContactMaterial m;
  m.restitution = 0.96;
  m.restitution_slope = 0.01;
  m.min_restitution = 0.75;
  m.friction = 0.25;
  m.tangential_restitution = 0.0;
  return m;
}

}  // namespace topspin::sim
