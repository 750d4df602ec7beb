// wavequad info MESH [--json]: validate and describe a mesh, and say what
// the repair would do or why the mesh is refused (exit 65).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "client/cli.h"
#include "client/mesh_flags.h"
#include "core/common/errors.h"
#include "core/mesh/io.h"
#include "core/mesh/validate.h"

namespace wq::cli {

namespace {

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += char(c);
    else if (c == '\n') o += "\\n";
    else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else o += char(c);
  }
  return o + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string json_topology(const Topology& t) {
  std::ostringstream o;
  o << "{\"vertices\": " << t.vertices << ", \"used_vertices\": " << t.used_vertices << ", \"faces\": " << t.faces
    << ", \"edges\": " << t.edges << ", \"boundary_edges\": " << t.boundary_edges
    << ", \"boundary_loops\": " << t.boundary_loops << ", \"components\": " << t.components
    << ", \"euler_characteristic\": " << t.euler_characteristic << ", \"manifold\": " << (t.manifold ? "true" : "false")
    << ", \"genus\": " << (t.genus ? std::to_string(*t.genus) : "null") << "}";
  return o.str();
}

std::string json_point(const Eigen::Vector3d& p) {
  return "[" + json_number(p[0]) + ", " + json_number(p[1]) + ", " + json_number(p[2]) + "]";
}

std::string to_json(const std::string& path, MeshFormat fmt, const MeshFindings& f, const std::string& refusal) {
  std::ostringstream o;
  o << "{\n  \"file\": " << json_string(path) << ",\n  \"format\": " << json_string(format_name(fmt)) << ",\n";
  o << "  \"input\": " << json_topology(f.input) << ",\n";
  o << "  \"polygons_not_triangles\": " << f.polygons_not_triangles << ",\n";
  o << "  \"bbox_min\": " << json_point(f.bbox_min) << ",\n  \"bbox_max\": " << json_point(f.bbox_max)
    << ",\n  \"bbox_diagonal\": " << json_number(f.bbox_diagonal) << ",\n";
  const SampleStats& e = f.edge_lengths;
  o << "  \"edge_length\": {\"count\": " << e.count << ", \"min\": " << json_number(e.min)
    << ", \"max\": " << json_number(e.max) << ", \"mean\": " << json_number(e.mean)
    << ", \"std\": " << json_number(e.std) << ", \"median\": " << json_number(e.median)
    << ", \"p90\": " << json_number(e.p90) << "},\n";
  o << "  \"sharp_edges\": {\"angle_degrees\": " << json_number(f.sharp_angle_degrees) << ", \"count\": " << f.sharp_edges
    << "},\n";
  o << "  \"findings\": [";
  bool first = true;
  for (const auto& it : f.items()) {
    if (!it.count) continue;
    o << (first ? "\n" : ",\n") << "    {\"kind\": " << json_string(it.kind) << ", \"count\": " << it.count
      << ", \"detail\": " << json_string(it.what) << ", \"examples\": [";
    for (size_t i = 0; i < it.examples.size(); ++i) o << (i ? ", " : "") << it.examples[i];
    o << "]" << (it.edges ? ", \"examples_are_vertex_pairs\": true" : "") << "}";
    first = false;
  }
  o << (first ? "],\n" : "\n  ],\n");
  o << "  \"repairs\": [";
  for (size_t i = 0; i < f.repairs.size(); ++i)
    o << (i ? ",\n" : "\n") << "    {\"action\": " << json_string(f.repairs[i].action)
      << ", \"count\": " << f.repairs[i].count << ", \"detail\": " << json_string(f.repairs[i].detail) << "}";
  o << (f.repairs.empty() ? "],\n" : "\n  ],\n");
  o << "  \"repaired\": " << (f.repaired ? json_topology(f.result) : "null") << ",\n";
  o << "  \"refused\": " << (refusal.empty() ? "null" : json_string(refusal)) << "\n}\n";
  return o.str();
}

int run_info(int argc, char** argv) {
  Args args("info", "info MESH [--json]",
            "Reads a mesh, validates it and prints V, F, E, components, boundary loops, Euler\n"
            "characteristic, genus, bounding box, edge-length statistics, sharp edges and every\n"
            "finding; then says what the repair would do, or why the mesh is refused (exit 65).");
  args.positional("MESH", "input mesh (OBJ, PLY, OFF, STL, Draco .drc)");
  args.flag("json", "print JSON instead of text");
  args.option("sharp-angle", "45", "angle (degrees) between face normals above which an edge counts as sharp");
  args.option("weld-tolerance", "1e-9", "weld vertices closer than this times the bounding-box diagonal");
  args.option("non-manifold", "refuse", "non-manifold edges: refuse | drop-faces");
  add_mesh_limit_flags(args);
  if (!args.parse(argc, argv)) return kOk;

  RepairOptions opt;
  opt.sharp_angle_degrees = args.number("sharp-angle");
  opt.weld_tolerance = args.number("weld-tolerance");
  if (!(opt.weld_tolerance >= 0) || !(opt.sharp_angle_degrees >= 0 && opt.sharp_angle_degrees <= 180))
    throw UsageError("info: --weld-tolerance must be >= 0 and --sharp-angle within 0..180");
  const std::string nm = args.get("non-manifold");
  if (nm == "drop-faces") opt.non_manifold_edges = NonManifoldEdgePolicy::DropFaces;
  else if (nm != "refuse") throw UsageError("info: --non-manifold must be refuse or drop-faces, got '" + nm + "'");
  opt.limits = read_options_from_flags(args, "info");

  const std::string path = args.pos(0);
  if (!input_readable(path)) return kNoInput;
  PolygonSoup soup = read_mesh(path, opt.limits);
  MeshFindings f;
  std::string refusal;
  try {
    prepare_surface(soup, opt, &f);
  } catch (const LimitExceeded&) {
    throw;
  } catch (const InvalidInput& e) {
    refusal = e.what();
  }
  // The format the bytes were read as (content first, then the name).
  MeshFormat fmt = MeshFormat::Unknown;
  {
    std::string head;
    std::FILE* fp = std::fopen(path.c_str(), "rb");
    if (fp) {
      head.resize(1 << 16);
      head.resize(std::fread(head.data(), 1, head.size(), fp));
      std::fclose(fp);
    }
    fmt = format_from_content(head);
    if (fmt == MeshFormat::Stl || fmt == MeshFormat::Unknown) fmt = format_from_name(path);
  }
  if (args.has("json")) {
    std::cout << to_json(path, fmt, f, refusal);
  } else {
    std::cout << path << " (" << format_name(fmt) << ")\n" << f.summary();
    if (!refusal.empty()) std::cout << "refused: " << refusal << "\n";
  }
  if (!refusal.empty()) {
    std::cerr << "wavequad: invalid input: " << refusal << "\n";
    return kDataErr;
  }
  return kOk;
}

const bool registered = register_command({"info", "validate and describe a mesh", run_info});

}  // namespace
}  // namespace wq::cli
