// The simulated table's contact material (the impact model itself is domain/surface_contact.h).
#pragma once

#include "topspin/domain/surface_contact.h"

namespace topspin::sim {

using domain::ContactMaterial;
using domain::ContactRegime;
using domain::ContactResponse;
using domain::resolve_contact;

// The table: mu = 0.25 (the value used with this model by Nakashima et al. 2010) and
// e = 0.96 - 0.01 |u_n| (0.93 at 3 m/s, Nakashima's 0.93). References disagree on e: the ITTF
// table rule (a ball dropped from 30 cm bounces to about 23 cm) means e ~ 0.88 at 2.4 m/s,
// the real MPI launcher bounces in ../shared/data measure ~0.96 at 2.9 m/s (scene_test).
// Their horizontal velocity ratio (0.65) is matched by the sliding regime with mu = 0.25.
ContactMaterial table_contact_material();

}  // namespace topspin::sim
