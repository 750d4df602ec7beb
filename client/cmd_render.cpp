// wavequad render MESH -o PICTURE.png: a headless software-rendered picture
// of a (quad) mesh, shaded, edges drawn, singular vertices marked by valence;
// or, with --dump DIR, the wave on the input with its extrema and the
// quasi-dual edges.
#include <iostream>
#include <sstream>

#include "client/cli.h"
#include "client/mesh_flags.h"
#include "core/common/errors.h"
#include "core/mesh/io.h"
#include "core/report/dump_scene.h"
#include "core/report/pictures.h"
#include "core/report/png.h"

namespace wq::cli {

namespace {

QuadMesh polygon_mesh(const PolygonSoup& soup, size_t& refused) {
  QuadMesh m;
  for (const auto& p : soup.points) m.add_vertex(to_om(p));
  refused = 0;
  for (size_t f = 0; f < soup.polygons.size(); ++f) {
    std::vector<QuadMesh::VertexHandle> vs;
    for (auto i : soup.polygons[f]) {
      if (i < 0 || i >= int64_t(soup.points.size()))
        throw InvalidInput("face " + std::to_string(f) + " names vertex " + std::to_string(i) + " of " +
                           std::to_string(soup.points.size()));
      vs.emplace_back(int(i));
    }
    if (vs.size() < 3 || !m.add_face(vs).is_valid()) ++refused;
  }
  return m;
}

// "X,Y,Z" -> a point; UsageError naming the flag otherwise.
Eigen::Vector3d parse_point(const std::string& text) {
  Eigen::Vector3d p;
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  if (!(in >> p.x() >> c1 >> p.y() >> c2 >> p.z()) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() ||
      !p.allFinite())
    throw UsageError("render: --look-at must be three finite numbers X,Y,Z, got '" + text + "'");
  return p;
}

int run_render(int argc, char** argv) {
  Args args("render", "render MESH -o PICTURE.png [options] | render --dump DIR -o PICTURE.png",
            "Draws a mesh into a PNG without a GPU or a display: flat-shaded faces, edges, and\n"
            "singular vertices marked (valence 3 blue, 5 red, others black). With --dump DIR it\n"
            "draws the wave written by `remesh --dump` on the input, maxima red, minima blue,\n"
            "quasi-dual edges red. The default view frames the whole object.");
  args.positional("MESH", "mesh to draw (OBJ, PLY, OFF, STL, Draco .drc)", false);
  args.option("o", "", "output picture (.png); required");
  args.option("dump", "", "draw the wave from this `remesh --dump` directory instead of MESH");
  args.option("width", "1200", "picture width in pixels");
  args.option("height", "900", "picture height in pixels");
  args.option("azimuth", "35", "view direction around the up axis, degrees");
  args.option("elevation", "25", "view direction above the horizontal plane, degrees");
  args.option("up", "y", "the object's up axis: x, y or z");
  args.option("fov", "30", "vertical field of view in degrees; 0 = orthographic");
  args.option("zoom", "1", "magnification (> 1 moves closer)");
  args.option("look-at", "", "X,Y,Z: the point the camera looks at (input units), e.g. a place a\n"
              "failure or warning names; default the bounding-box centre");
  args.option("supersample", "2", "samples per pixel side, 1..4 (smooth edges)");
  args.flag("no-edges", "do not draw the edges");
  args.flag("no-singularities", "do not mark singular vertices");
  add_mesh_limit_flags(args);
  if (!args.parse(argc, argv)) return kOk;

  const std::string out = args.get("o");
  if (out.empty()) throw UsageError("render: -o PICTURE.png is required");
  const bool from_dump = !args.get("dump").empty();
  if (from_dump == (args.pos_count() > 0))
    throw UsageError("render: give either MESH or --dump DIR");
  View view;
  const long long w = args.integer("width"), h = args.integer("height"), ss = args.integer("supersample");
  if (w < 1 || h < 1 || w > 16384 || h > 16384) throw UsageError("render: --width and --height must be in 1..16384");
  if (ss < 1 || ss > 4) throw UsageError("render: --supersample must be in 1..4");
  view.width = int(w);
  view.height = int(h);
  view.supersample = int(ss);
  view.azimuth_deg = args.number("azimuth");
  view.elevation_deg = args.number("elevation");
  view.fov_deg = args.number("fov");
  view.zoom = args.number("zoom");
  if (!(view.zoom > 0)) throw UsageError("render: --zoom must be positive");
  view.up = parse_up_axis(args.get("up"));
  if (!args.get("look-at").empty()) view.look_at = parse_point(args.get("look-at"));
  PictureStyle style;
  style.draw_edges = !args.has("no-edges");
  style.mark_singularities = !args.has("no-singularities");

  Image img;
  if (from_dump) {
    img = render(wave_scene_from_dump(args.get("dump"), style), view);
  } else {
    const std::string in = args.pos(0);
    if (!input_readable(in)) return kNoInput;
    const PolygonSoup soup = read_mesh(in, read_options_from_flags(args, "render"));
    size_t refused = 0;
    const QuadMesh mesh = polygon_mesh(soup, refused);
    if (refused)
      std::cerr << "wavequad: " << refused << " face(s) of " << in
                << " are degenerate or non-manifold and are not drawn\n";
    img = render_quad_mesh(mesh, view, style);
  }
  try {
    write_png(out, img);
  } catch (const InvalidInput& e) {
    std::cerr << "wavequad: " << e.what() << "\n";
    return kCantCreate;
  }
  std::cerr << "wrote " << out << " (" << view.width << "x" << view.height << ")\n";
  return kOk;
}

const bool registered = register_command({"render", "draw a mesh, or a --dump directory's wave, into a PNG", run_render});

}  // namespace

}  // namespace wq::cli
