// wavequad remesh: the whole pipeline in-process.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <algorithm>
#include <mutex>
#include <sstream>

#include <google/protobuf/util/json_util.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "client/cli.h"
#include "client/remesh_flags.h"
#include "core/common/errors.h"
#include "core/field/dump.h"
#include "core/mesh/io.h"
#include "core/msc/dump.h"
#include "core/pipeline.h"
#include "core/report/html.h"
#include "core/report/pictures.h"
#include "core/report/png.h"
#include "core/wave/dump.h"

namespace wq::cli {

namespace {

// Per-stage progress on stderr: a bar redrawn in place on a terminal, one
// line per finished stage otherwise.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO)) {}

  void operator()(const Progress& p) {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mu_);
    if (p.stage != stage_) {
      end_stage();
      stage_ = p.stage;
      start_ = std::chrono::steady_clock::now();
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (tty_) {
      const int width = 30, filled = int(p.fraction * width + 0.5);
      std::fprintf(stderr, "\r%-8s [%s%s] %3d%% %6.2fs %-32.32s", p.stage.c_str(),
                   std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(),
                   int(p.fraction * 100 + 0.5), secs, p.message.c_str());
      std::fflush(stderr);
    }
  }
  void finish() {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mu_);
    end_stage();
    stage_.clear();
  }

 private:
  // A terminal gets a newline under the finished bar; a log gets one line.
  void end_stage() {
    if (stage_.empty()) return;
    if (tty_) {
      std::cerr << "\n";
    } else {
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      std::fprintf(stderr, "%-8s done in %.3f s\n", stage_.c_str(), secs);
    }
  }

  bool quiet_, tty_;
  std::mutex mu_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
};

void write_dump(const std::string& dir, const PipelineArtifacts& art) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InvalidInput("cannot create dump directory '" + dir + "': " + ec.message());
  dump_fields(dir, art.surface, art.fields);
  dump_wave(dir, art.surface, art.wave);
  dump_msc(dir, art.surface, art.complex);
}

// The batch driver's summary: the effective sizing, then each stage with its
// time and its counts.
void print_stage_table(std::ostream& os, const wavequad::v1::Report& report, const PipelineArtifacts& art) {
  const double to_input = 1.0 / art.surface.to_unit.scale;
  os << "sizing: quad " << art.sizing.quad_x * to_input << " x " << art.sizing.quad_y * to_input
     << " (input units, from " << art.sizing.rule << "), subdivision s = " << art.sizing.subdivision << " ("
     << art.sizing.subdivision_rule << ")\n";
  double total = 0;
  for (const auto& st : report.stages()) {
    total += st.seconds();
    std::ostringstream figs;
    std::vector<std::pair<std::string, double>> sorted(st.figures().begin(), st.figures().end());
    std::sort(sorted.begin(), sorted.end());
    for (auto& [k, v] : sorted) figs << " " << k << "=" << v;
    char line[64];
    std::snprintf(line, sizeof line, "%-8s %8.3f s", st.name().c_str(), st.seconds());
    os << line << figs.str() << "\n";
  }
  char line[64];
  std::snprintf(line, sizeof line, "%-8s %8.3f s", "total", total);
  os << line << "\n";
}

int run_remesh(int argc, char** argv) {
  Args args("remesh", "remesh IN -o OUT [options]",
            "Remeshes the triangle mesh IN into a pure quad mesh (wave-based anisotropic\n"
            "quadrangulation). Without --quads, --size or --size-x/--size-y the target is about\n"
            "(input triangles / 8) quads, clamped to [200, 20000]. Without --subdivision, the charts\n"
            "are sized s quads wide, s the smallest integer whose chart side holds 8 median input\n"
            "edges after at most 1.5x refinement and whose refinement is estimated to stay within\n"
            "200000 vertices (capped at 6), and the quads along each strip of charts follow its\n"
            "length, fitted to --quads; with --subdivision s every chart is s x s quads.");
  args.positional("IN", "input mesh (OBJ, PLY, OFF, STL, Draco .drc)");
  args.option("o", "", "output quad mesh (.obj, .ply, .off, .drc); required");
  add_remesh_flags(args);
  args.option("dump", "", "directory to write the fields, the wave and the complex to, for inspection");
  args.option("report", "", "write the report (stage timings and counts, singularities, quad angles,\n"
              "      fit error, distances) as JSON (protobuf JSON mapping) to this file");
  args.option("picture", "", "write a PNG of the quad mesh to this file: shaded, edges drawn, singularities\n"
              "      of valence 3 blue, 5 red, others black (other views: wavequad render)");
  args.option("html", "", "write one self-contained HTML page with the pictures, the histograms (SVG)\n"
              "      and the report's figures to this file");
  args.flag("quiet", "no progress on stderr");
  args.option("log-level", "off", "solver log on stderr: off | warn | info | debug");
  if (!args.parse(argc, argv)) return kOk;
  if (args.get("o").empty()) throw UsageError("remesh: -o OUT is required");
  const std::string level_name = args.get("log-level");
  const auto level = spdlog::level::from_str(level_name);
  if (level == spdlog::level::off && level_name != "off")
    throw UsageError("remesh: --log-level must be off, warn, info or debug, not '" + level_name + "'");
  std::shared_ptr<spdlog::logger> logger;
  if (level != spdlog::level::off) {
    logger = std::make_shared<spdlog::logger>("wavequad", std::make_shared<spdlog::sinks::stderr_sink_mt>());
    logger->set_level(level);
    logger->set_pattern("[%H:%M:%S.%e] %v");
  }

  const std::string in = args.pos(0), out_path = args.get("o");
  if (!std::filesystem::exists(in)) {
    std::cerr << "wavequad: cannot open input '" << in << "': no such file\n";
    return kNoInput;
  }
  // An output whose directory is missing fails now, not after a remesh of minutes.
  for (const char* flag : {"o", "report", "picture", "html"}) {
    const std::filesystem::path out = args.get(flag);
    if (out.empty() || out.parent_path().empty()) continue;
    if (!std::filesystem::is_directory(out.parent_path())) {
      const std::string dash = std::string(flag).size() == 1 ? "-" : "--";
      std::cerr << "wavequad: cannot write '" << out.string() << "' (" << dash << flag << "): no directory '"
                << out.parent_path().string() << "'\n";
      return kCantCreate;
    }
  }
  RemeshRequestSpec spec = remesh_spec_from_flags(args);
  PolygonSoup soup = read_mesh(in, spec.read);

  ProgressPrinter printer(args.has("quiet"));
  StageContext ctx([&](const Progress& p) { printer(p); }, nullptr, logger);
  PipelineArtifacts art;
  RemeshOutput result;
  try {
    result = remesh(soup, spec.constraints, spec.options, ctx, spec.pipeline, &art);
  } catch (const NumericalFailure&) {
    // What the stages made before the failure is what shows why it failed.
    printer.finish();
    if (!args.get("dump").empty()) {
      try {
        write_dump(args.get("dump"), art);
        std::cerr << "wavequad: wrote what the stages made before the failure to " << args.get("dump") << "\n";
      } catch (const std::exception& e) {  // the failure, not the dump, is the news
        std::cerr << "wavequad: no dump of the failed run: " << e.what() << "\n";
      }
    }
    throw;
  } catch (...) {
    printer.finish();
    throw;
  }
  printer.finish();

  if (!args.get("dump").empty()) write_dump(args.get("dump"), art);
  try {
    write_mesh(out_path, result.mesh);
  } catch (const InvalidInput& e) {
    std::cerr << "wavequad: cannot write '" << out_path << "': " << e.what() << "\n";
    return kCantCreate;
  }
  if (!args.get("report").empty()) {
    // The same JSON as `submit --report` (client/remote.cpp): camelCase names, zeros printed.
    std::string json;
    google::protobuf::util::JsonPrintOptions jopt;
    jopt.add_whitespace = true;
    jopt.always_print_primitive_fields = true;
    const auto status = google::protobuf::util::MessageToJsonString(result.report, &json, jopt);
    if (!status.ok()) {
      std::cerr << "wavequad: cannot write the report as JSON: " << status.message() << "\n";
      return kSoftware;
    }
    std::ofstream f(args.get("report"));
    if (!f || !(f << json << "\n")) {
      std::cerr << "wavequad: cannot write report '" << args.get("report") << "'\n";
      return kCantCreate;
    }
  }
  const std::string picture_path = args.get("picture"), html_path = args.get("html");
  if (!picture_path.empty() || !html_path.empty()) {
    // Rendered once: the page's first picture is the quad mesh that --picture writes.
    std::vector<HtmlPicture> pictures;
    if (!html_path.empty())
      pictures = remesh_pictures(result.mesh, &art.surface, &art.wave, &art.complex);
    else
      pictures.push_back({"", encode_png(render_quad_mesh(result.mesh))});
    if (!picture_path.empty()) {
      std::ofstream f(picture_path, std::ios::binary);
      if (!f || !f.write(pictures.front().png.data(), std::streamsize(pictures.front().png.size()))) {
        std::cerr << "wavequad: cannot write picture '" << picture_path << "'\n";
        return kCantCreate;
      }
    }
    if (!html_path.empty()) {
      try {
        write_report_html(html_path, result.report, pictures);
      } catch (const InvalidInput& e) {
        std::cerr << "wavequad: cannot write '" << html_path << "': " << e.what() << "\n";
        return kCantCreate;
      }
    }
  }
  if (!args.has("quiet")) print_stage_table(std::cerr, result.report, art);
  warn_about_quality(result.report, out_path);
  return kOk;
}

const bool registered =
    register_command({"remesh", "remesh a triangle mesh into quads, in-process", run_remesh});

}  // namespace
}  // namespace wq::cli
