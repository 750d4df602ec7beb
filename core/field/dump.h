#pragma once
// Writes the fields so a person can look at them (`wavequad remesh --dump DIR`):
//   DIR/fields.ply    the surface with per-vertex cross direction (cx cy cz),
//                     sizes mu and eta (quad-chart sizes, input units),
//                     feature and corner flags, and per-face singularity index;
//   DIR/cross.ply     the cross field as line segments (two per vertex);
//   DIR/features.ply  the feature edges as line segments.
// Positions are in input units. Throws InvalidInput if DIR cannot be written.
#include <string>

#include "core/field/fields.h"

namespace wq {

void dump_fields(const std::string& dir, const Surface& surface, const FieldResult& fields);

}  // namespace wq
