// The table (topspin/domain/table.h) as a shared parameter group: a graph sets it once as
// settings.table.{length, width, net_x, net_height, net_overhang, surface_z} and every node that
// models the table reads it; a node's own params.table.<name> overrides it.
//   settings: {table: {net_height: 0}}      # a table without a net, for every node
//   --set settings.table.net_height=0       # the same from the command line
#pragma once

#include <stdexcept>
#include <string>

#include <topspin/node.h>

#include "topspin/domain/table.h"

namespace topspin::domain_params {

inline domain::TableGeometry table_from_params(const Params& p) {
  domain::TableGeometry t;
  t.length = p.real("table.length");
  t.width = p.real("table.width");
  t.net_x = p.real("table.net_x");
  t.net_height = p.real("table.net_height");
  t.net_overhang = p.real("table.net_overhang");
  t.surface_z = p.real("table.surface_z");
  return t;
}

// `surface_z_supported`: false for a node whose models put the surface at z = 0; validation then
// refuses another surface_z and points to the data source's z offset, which moves the data instead.
inline void add_table_params(NodeSpec& spec, bool surface_z_supported = true) {
  const domain::TableGeometry d;
  spec.shared_params(
      "table",
      {ParamSpec::real("length", d.length).unit("m").range(0.5, 10).doc("Table length along x (ITTF 2.74 m)."),
       ParamSpec::real("width", d.width).unit("m").range(0.2, 5).doc("Table width along y (ITTF 1.525 m)."),
       ParamSpec::real("net_x", d.net_x).unit("m").positive().doc("The net's plane x = net_x (inside the table)."),
       ParamSpec::real("net_height", d.net_height)
           .unit("m")
           .range(0, 1)
           .doc("Net top above the surface; 0: no net (nothing touches it, every flight clears it)."),
       ParamSpec::real("net_overhang", d.net_overhang).unit("m").range(0, 1).doc("Net beyond each side line."),
       ParamSpec::real("surface_z", d.surface_z)
           .unit("m")
           .range(-1, 1)
           .doc("The surface's z in the positions' frame (-ball radius when the origin is the ball's centre "
                "at contact).")});
  const std::string type = spec.type();
  spec.rule([surface_z_supported, type](const Params& p) {
    const domain::TableGeometry t = table_from_params(p);
    if (const std::string why = t.validate(); !why.empty()) throw std::invalid_argument("table: " + why);
    if (!surface_z_supported && t.surface_z != 0)
      throw std::invalid_argument("table.surface_z = " + std::to_string(t.surface_z) + ": " + type +
                                  " models the surface at z = 0; shift the data at its source instead "
                                  "(e.g. eval/CsvFlightSource z_offset)");
  });
}

}  // namespace topspin::domain_params
