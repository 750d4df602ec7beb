// wavequad convert IN OUT: any readable mesh format to OBJ, PLY, OFF or
// Draco, polygons kept as they are (no validation or repair).
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>

#include "client/cli.h"
#include "client/mesh_flags.h"
#include "core/mesh/io.h"

namespace wq::cli {

namespace {

int run_convert(int argc, char** argv) {
  Args args("convert", "convert IN OUT [--draco-mode exact|compact] [--quantization BITS]",
            "Converts a mesh between formats, by the output's extension (.obj, .ply, .off, .drc).\n"
            "Vertices and polygons are written as read. Draco exact mode keeps positions bit for\n"
            "bit and the order of everything; compact mode quantizes positions and recovers the\n"
            "order through a vertex id attribute (vertices no face uses are not kept).");
  args.positional("IN", "input mesh (OBJ, PLY, OFF, STL, Draco .drc)");
  args.positional("OUT", "output mesh (.obj, .ply (binary), .off, .drc)");
  args.option("draco-mode", "exact", "Draco encoding: exact (sequential, lossless) | compact (edgebreaker, quantized)");
  args.option("quantization", "14", "compact mode: position quantization bits, 1..30");
  args.option("compression-level", "7", "compact mode: 0 (fastest) .. 10 (smallest)");
  add_mesh_limit_flags(args);
  if (!args.parse(argc, argv)) return kOk;

  DracoOptions draco;
  const std::string mode = args.get("draco-mode");
  if (mode == "compact") draco.mode = DracoOptions::Compact;
  else if (mode != "exact") throw UsageError("convert: --draco-mode must be exact or compact, got '" + mode + "'");
  const long long bits = args.integer("quantization"), level = args.integer("compression-level");
  if (bits < 1 || bits > 30) throw UsageError("convert: --quantization must be within 1..30");
  if (level < 0 || level > 10) throw UsageError("convert: --compression-level must be within 0..10");
  draco.quantization_bits = int(bits);
  draco.compression_level = int(level);
  const ReadOptions limits = read_options_from_flags(args, "convert");

  const std::string in = args.pos(0), out = args.pos(1);
  const MeshFormat fmt = format_from_name(out);
  if (fmt == MeshFormat::Unknown || fmt == MeshFormat::Stl)
    throw UsageError("convert: cannot tell the output format from '" + out + "' (use .obj, .ply, .off or .drc)");
  if (!input_readable(in)) return kNoInput;

  const PolygonSoup soup = read_mesh(in, limits);
  const std::string bytes = write_mesh_bytes(soup, fmt, draco);  // bad data: InvalidInput, exit 65
  std::ofstream f(out, std::ios::binary | std::ios::trunc);
  if (f) f.write(bytes.data(), std::streamsize(bytes.size()));
  if (f) f.close();
  if (!f) {
    std::cerr << "wavequad: cannot create '" << out << "': " << std::strerror(errno) << "\n";
    return kCantCreate;
  }
  std::cerr << "wrote " << out << ": " << soup.points.size() << " vertices, " << soup.polygons.size() << " faces, "
            << bytes.size() << " bytes\n";
  return kOk;
}

const bool registered = register_command({"convert", "convert a mesh between OBJ, PLY, OFF and Draco", run_convert});

}  // namespace
}  // namespace wq::cli
