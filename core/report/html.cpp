#include "core/report/html.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/common/errors.h"
#include "core/report/json.h"
#include "core/report/png.h"

namespace wq {

namespace v1 = wavequad::v1;

std::vector<HtmlPicture> remesh_pictures(const QuadMesh& quads, const Surface* surface, const WaveResult* wave,
                                         const QuasiDualComplex* complex, const View& view,
                                         const PictureStyle& style) {
  std::vector<HtmlPicture> out;
  out.push_back({"Quad mesh: singularities of valence 3 blue, 5 red, others black",
                 encode_png(render_quad_mesh(quads, view, style))});
  if (surface && wave && wave->f.size() == surface->mesh.n_vertices())
    out.push_back({"Wave cc on the input: maxima red, minima blue, quasi-dual edges red",
                   encode_png(render_wave(*surface, *wave, complex, view, style))});
  return out;
}

std::string base64_encode(const std::string& bytes) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t n = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    out += abc[(n >> 18) & 63];
    out += abc[(n >> 12) & 63];
    out += abc[(n >> 6) & 63];
    out += abc[n & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t n = uint8_t(bytes[i]) << 16;
    out += abc[(n >> 18) & 63];
    out += abc[(n >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t n = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += abc[(n >> 18) & 63];
    out += abc[(n >> 12) & 63];
    out += abc[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string num(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

struct Table {
  std::ostringstream html;
  explicit Table(const std::string& caption) { html << "<table><caption>" << escape(caption) << "</caption>\n"; }
  void row(const std::string& name, const std::string& value) {
    html << "<tr><th>" << escape(name) << "</th><td>" << escape(value) << "</td></tr>\n";
  }
  void row(const std::string& name, double value) { row(name, num(value, 6)); }
  std::string str() { return html.str() + "</table>\n"; }
};

std::string stats_text(const v1::Statistics& s) {
  return "min " + num(s.min()) + ", median " + num(s.median()) + ", mean " + num(s.mean()) + ", p90 " +
         num(s.p90()) + ", max " + num(s.max()) + " (n = " + std::to_string(s.count()) + ")";
}

}  // namespace

std::string histogram_svg(const v1::Histogram& h, const std::string& title, const std::string& x_label,
                          bool fraction) {
  const int bins = h.counts_size();
  const double w = 480, ht = 220, left = 48, right = 12, top = 24, bottom = 40;
  const double pw = w - left - right, ph = ht - top - bottom;
  uint64_t total = h.below() + h.above();
  uint64_t peak = 0;
  for (auto c : h.counts()) {
    total += c;
    peak = std::max<uint64_t>(peak, c);
  }
  const double ymax = peak == 0 ? 1.0 : (fraction ? double(peak) / double(total) : double(peak));
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << ht
    << "\" viewBox=\"0 0 " << w << " " << ht << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  s << "<text x=\"" << w / 2 << "\" y=\"15\" text-anchor=\"middle\" font-size=\"13\">" << escape(title)
    << "</text>\n";
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"#fafafa\" stroke=\"#999\"/>\n";
  for (int k = 0; k < bins; ++k) {
    const double v = fraction ? (total ? double(h.counts(k)) / double(total) : 0.0) : double(h.counts(k));
    const double bh = ph * v / ymax;
    const double x = left + pw * k / std::max(bins, 1);
    s << "<rect x=\"" << num(x, 6) << "\" y=\"" << num(top + ph - bh, 6) << "\" width=\""
      << num(pw / std::max(bins, 1) * 0.9, 6) << "\" height=\"" << num(bh, 6) << "\" fill=\"#4a78c8\"><title>["
      << num(h.lower() + k * h.width()) << ", " << num(h.lower() + (k + 1) * h.width()) << "): " << h.counts(k)
      << "</title></rect>\n";
  }
  // Axis labels: the range ends and the middle, and the vertical maximum.
  const double hi = h.lower() + bins * h.width();
  for (int k = 0; k <= 4; ++k) {
    const double x = left + pw * k / 4.0;
    s << "<text x=\"" << num(x, 6) << "\" y=\"" << top + ph + 14 << "\" text-anchor=\"middle\">"
      << num(h.lower() + (hi - h.lower()) * k / 4.0) << "</text>\n";
  }
  s << "<text x=\"" << w / 2 << "\" y=\"" << ht - 6 << "\" text-anchor=\"middle\">" << escape(x_label)
    << "</text>\n";
  s << "<text x=\"" << left - 4 << "\" y=\"" << top + 8 << "\" text-anchor=\"end\">"
    << (fraction ? num(ymax, 3) : std::to_string(peak)) << "</text>\n";
  s << "<text x=\"" << left - 4 << "\" y=\"" << top + ph << "\" text-anchor=\"end\">0</text>\n";
  if (h.below() + h.above() > 0)
    s << "<text x=\"" << w - right << "\" y=\"" << top + 12 << "\" text-anchor=\"end\" fill=\"#a00\">"
      << h.below() << " below, " << h.above() << " above</text>\n";
  s << "</svg>\n";
  return s.str();
}

std::string report_html(const v1::Report& r, const std::vector<HtmlPicture>& pictures, const std::string& title) {
  std::ostringstream p;
  p << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << escape(title)
    << "</title>\n<style>body{font-family:sans-serif;margin:24px;color:#222}"
       "table{border-collapse:collapse;margin:12px 24px 12px 0;display:inline-table;vertical-align:top}"
       "caption{font-weight:bold;text-align:left;padding:4px 0}th,td{border:1px solid #ccc;padding:3px 8px;"
       "text-align:left;font-weight:normal}th{background:#f3f3f3}figure{display:inline-block;margin:8px}"
       "img{max-width:100%;border:1px solid #ddd}.hist{display:inline-block;margin:8px}"
       "pre{background:#f7f7f7;padding:8px;overflow:auto;font-size:12px}</style></head><body>\n";
  p << "<h1>" << escape(title) << "</h1>\n";
  if (!r.version().empty()) p << "<p>" << escape(r.version()) << "</p>\n";

  for (const auto& pic : pictures)
    p << "<figure><img alt=\"" << escape(pic.title) << "\" src=\"data:image/png;base64," << base64_encode(pic.png)
      << "\"><figcaption>" << escape(pic.title) << "</figcaption></figure>\n";

  {
    Table t("Result");
    t.row("quads", std::to_string(r.quads().quads()));
    t.row("vertices", std::to_string(r.quads().vertices()));
    t.row("singularities N_sp", std::to_string(r.singularities().count()));
    for (const auto& vc : r.singularities().interior_valences())
      t.row("  valence " + std::to_string(vc.valence()), std::to_string(vc.count()));
    t.row("  on the boundary", std::to_string(r.singularities().boundary()));
    t.row("mean |angle - 90|", num(r.quads().mean_abs_deviation_from_90()) + " deg");
    t.row("corners within 90 +- 10", num(100 * r.quads().share_within_10_of_90()) + " %");
    t.row("min scaled Jacobian", r.quads().scaled_jacobian().min());
    t.row("inverted quads", std::to_string(r.quads().inverted_quads()));
    t.row("edge length", stats_text(r.quads().edge_length()));
    t.row("fit error median / p90", num(r.fit_error().error().median()) + " / " + num(r.fit_error().error().p90()));
    t.row("|fit error| median / p90",
          num(r.fit_error().abs_error().median()) + " / " + num(r.fit_error().abs_error().p90()));
    p << t.str();
  }
  {
    const auto& d = r.distances();
    Table t("Distance to the input");
    t.row("Hausdorff", num(d.hausdorff()) + " (" + num(100 * d.hausdorff_relative()) + " % of diagonal)");
    auto at = [&](const wavequad::v1::Point3& p) {
      return " at (" + num(p.x()) + ", " + num(p.y()) + ", " + num(p.z()) + ")";
    };
    t.row("quads -> input max / mean",
          num(d.quads_to_input_max()) + " / " + num(d.quads_to_input_mean()) + "; max" + at(d.quads_to_input_max_at()));
    t.row("input -> quads max / mean",
          num(d.input_to_quads_max()) + " / " + num(d.input_to_quads_mean()) + "; max" + at(d.input_to_quads_max_at()));
    t.row("bounding-box diagonal", d.bbox_diagonal());
    const auto& f = r.feature_alignment();
    t.row("feature edges", std::to_string(f.feature_edges()));
    t.row("feature distance max / mean", num(f.max_distance()) + " / " + num(f.mean_distance()));
    t.row("feature covered", num(100 * f.covered_share()) + " %");
    p << t.str();
  }
  {
    Table t("Stages");
    for (const auto& s : r.stages()) {
      std::string figs = num(s.seconds()) + " s";
      std::vector<std::pair<std::string, double>> sorted(s.figures().begin(), s.figures().end());
      std::sort(sorted.begin(), sorted.end());
      for (const auto& [k, v] : sorted) figs += "; " + k + " " + num(v, 8);
      t.row(s.name(), figs);
    }
    t.row("refined vertices N_v", std::to_string(r.fields().refined_vertices()));
    t.row("charts N_c", std::to_string(r.param().charts()));
    t.row("wave iterations", std::to_string(r.wave().iterations()));
    t.row("wave energy edge / norm / rank",
          num(r.wave().edge_energy()) + " / " + num(r.wave().norm_energy()) + " / " + num(r.wave().rank_energy()));
    t.row("wave |f| within 0.9 - 1.1", num(100 * r.wave().unit_amplitude_share()) + " %");
    t.row("corners with |cc| < 0.5",
          std::to_string(r.wave().weak_corners()) + " of " + std::to_string(r.wave().corner_amplitude().count()));
    t.row("critical points min / saddle / max", std::to_string(r.msc().minima()) + " / " +
                                                    std::to_string(r.msc().saddles()) + " / " +
                                                    std::to_string(r.msc().maxima()));
    p << t.str();
  }
  {
    const auto& in = r.input();
    Table t("Input");
    t.row("vertices / faces", std::to_string(in.vertices()) + " / " + std::to_string(in.faces()));
    t.row("euler / genus / boundary loops", std::to_string(in.euler_characteristic()) + " / " +
                                                std::to_string(in.genus()) + " / " +
                                                std::to_string(in.boundary_loops()));
    t.row("manifold", in.manifold() ? "yes" : "no");
    for (const auto& f : in.findings()) t.row("found: " + f.kind(), f.detail());
    for (const auto& rep : in.repairs()) t.row("repaired: " + rep.action(), rep.detail());
    p << t.str();
  }
  p << "<h2>Histograms</h2>\n";
  p << "<div class=\"hist\">" << histogram_svg(r.quads().corner_angle_hist(), "Quad corner angles", "degrees")
    << "</div>\n";
  p << "<div class=\"hist\">"
    << histogram_svg(r.quads().scaled_jacobian_hist(), "Scaled Jacobian per quad", "scaled Jacobian") << "</div>\n";
  p << "<div class=\"hist\">"
    << histogram_svg(r.fit_error().hist(), "Fit error (A_q - B_q) / B_q", "fit error") << "</div>\n";
  p << "<details><summary>Full report (JSON)</summary><pre>" << escape(report_to_json(r)) << "</pre></details>\n";
  p << "</body></html>\n";
  return p.str();
}

void write_report_html(const std::string& path, const v1::Report& report, const std::vector<HtmlPicture>& pictures,
                       const std::string& title) {
  const std::string html = report_html(report, pictures, title);
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InvalidInput("cannot create " + path);
  out.write(html.data(), std::streamsize(html.size()));
  if (!out) throw InvalidInput("cannot write " + path);
}

}  // namespace wq
