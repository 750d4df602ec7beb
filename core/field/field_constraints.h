#pragma once
// wavequad.v1.Constraints checked against the surface and turned into what
// the field steps use. Indices in the message refer to the input mesh; they
// are mapped through Surface::vertex_of_input / input_face_of. Everything
// that is refused names the constraint ("constraints.sizes[2].region...").
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/field/cross_field.h"
#include "core/field/features.h"
#include "core/field/size_field.h"
#include "wavequad/v1/constraints.pb.h"

namespace wq {

struct ResolvedRegion {
  enum class Kind { Vertices, Faces, Box, Sphere } kind = Kind::Box;
  std::string name;
  std::vector<uint8_t> vertex_in;      // Vertices: per mesh vertex (refinement keeps it)
  std::vector<uint8_t> input_face_in;  // Faces: per input face
  Eigen::Vector3d lo, hi;              // Box, unit frame
  Eigen::Vector3d center;              // Sphere, unit frame
  double radius = 0;
};

struct ResolvedSize {
  ResolvedRegion region;
  bool has_x = false, has_y = false;
  double log_x = 0, log_y = 0;  // log chart size, unit frame
  double weight = 1;
};

struct ResolvedAnisotropy {
  ResolvedRegion region;
  bool from_curvature = false;
  double log_ratio = 0;
  double max_ratio = 4;
  double weight = 0.3;
};

struct ResolvedStroke {
  std::string name;
  std::vector<Eigen::Vector3d> points, directions;  // unit frame
  double weight = 1;
};

struct ResolvedConstraints {
  FieldOptions options;  // with the constraint's angles and weights applied
  FeatureInputs features;
  std::vector<ResolvedStroke> strokes;
  std::vector<ResolvedSize> sizes;
  std::vector<ResolvedAnisotropy> anisotropy;
  // Vertex-set regions, for the refinement to carry.
  std::vector<std::vector<uint8_t>*> vertex_tags();
};

// Throws InvalidInput naming the first constraint that is out of range,
// empty or contradictory.
ResolvedConstraints resolve_constraints(const wavequad::v1::Constraints& c, const Surface& s,
                                        const FieldOptions& options);

// Per mesh edge: whether the region holds it (an endpoint in a vertex set,
// a face in the face set, a point of the edge in the box or sphere).
std::vector<uint8_t> region_edges(const ResolvedRegion& r, const Surface& s);

// Stroke samples snapped to their nearest vertices, as cross targets.
// Throws InvalidInput if a stroke point is far from the surface.
std::vector<DirectionTarget> stroke_targets(const std::vector<ResolvedStroke>& strokes,
                                            const Surface& s, const TangentSpaces& tangents,
                                            double max_distance);

// The least-squares problem of eq. 14 for the current mesh and frames.
SizeProblem build_size_problem(const ResolvedConstraints& rc, const Surface& s,
                               const TangentSpaces& tangents, const EdgeFrames& frames,
                               const CurvatureField& curvature);

}  // namespace wq
