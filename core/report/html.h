#pragma once
// One self-contained HTML page per remesh: the pictures (PNG inlined as
// base64), the histograms as inline SVG, and the report's figures.
#include <string>
#include <vector>

#include "core/mesh/surface.h"
#include "core/msc/quasi_dual.h"
#include "core/report/pictures.h"
#include "core/wave/wave.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

struct HtmlPicture {
  std::string title;
  std::string png;  // encoded PNG bytes
};

// The pictures of one remesh, encoded: the quad mesh, and (when the wave is
// given) the wave on the input with its extrema and quasi-dual edges.
std::vector<HtmlPicture> remesh_pictures(const QuadMesh& quads, const Surface* surface, const WaveResult* wave,
                                         const QuasiDualComplex* complex, const View& view = {},
                                         const PictureStyle& style = {});

std::string base64_encode(const std::string& bytes);

// A bar chart of the histogram; the vertical axis is the fraction of all
// counted values (paper Fig. 7) when `fraction`, else the count.
std::string histogram_svg(const wavequad::v1::Histogram& h, const std::string& title,
                          const std::string& x_label, bool fraction = true);

std::string report_html(const wavequad::v1::Report& report, const std::vector<HtmlPicture>& pictures,
                        const std::string& title = "wavequad remesh report");

// Throws InvalidInput when the file cannot be written.
void write_report_html(const std::string& path, const wavequad::v1::Report& report,
                       const std::vector<HtmlPicture>& pictures,
                       const std::string& title = "wavequad remesh report");

}  // namespace wq
