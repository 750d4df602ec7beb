#include "core/report/fit_error.h"

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Dense>

#include "core/common/errors.h"
#include "core/report/distances.h"
#include "core/report/statistics.h"

namespace wq {

namespace {

// Sum over the face's edges of the metric tensors X X^T/mu^2 + Y Y^T/eta^2,
// each edge's frame seen in this face (ALGORITHM.md §0).
Eigen::Matrix3d face_metric(const Surface& surface, const FieldResult& fields, int face) {
  const TriMesh& m = surface.mesh;
  const auto fh = m.face_handle(face);
  std::array<Eigen::Vector3d, 3> p;
  int k = 0;
  for (auto v : m.fv_range(fh)) p[k++] = to_eigen(m.point(v));
  Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
  Eigen::Matrix3d metric = Eigen::Matrix3d::Zero();
  if (n.norm() <= 0) return metric;
  n.normalize();
  for (auto e : m.fe_range(fh)) {
    const auto h0 = m.halfedge_handle(e, 0);
    Eigen::Vector3d ehat = to_eigen(m.point(m.to_vertex_handle(h0))) - to_eigen(m.point(m.from_vertex_handle(h0)));
    if (ehat.norm() <= 0) continue;
    ehat.normalize();
    const double psi = fields.frames.angle[e.idx()];
    const Eigen::Vector3d x = std::cos(psi) * ehat + std::sin(psi) * n.cross(ehat);
    const Eigen::Vector3d y = n.cross(x);
    const double mu = std::exp(fields.sizes.log_mu[e.idx()]);
    const double eta = std::exp(fields.sizes.log_eta[e.idx()]);
    metric += x * x.transpose() / (mu * mu) + y * y.transpose() / (eta * eta);
  }
  return metric / 3.0;
}

// The 3D image of the chart's u axis on face f: d x / d u of the linear map
// from the face's (u, v) corners to its 3D corners.
Eigen::Vector3d chart_u_direction(const Surface& surface, const ChartParameterization& param, int face) {
  const TriMesh& m = surface.mesh;
  std::array<Eigen::Vector3d, 3> p;
  int k = 0;
  for (auto v : m.fv_range(m.face_handle(face))) p[k++] = to_eigen(m.point(v));
  const auto& uv = param.face_uv[face];
  Eigen::Matrix2d duv;
  duv.col(0) = uv[1] - uv[0];
  duv.col(1) = uv[2] - uv[0];
  if (std::abs(duv.determinant()) <= 0) return Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 2> dx;
  dx.col(0) = p[1] - p[0];
  dx.col(1) = p[2] - p[0];
  const Eigen::Matrix<double, 3, 2> jac = dx * duv.inverse();
  return jac.col(0);
}

}  // namespace

double target_size_along(const Surface& surface, const FieldResult& fields, int face,
                         const Eigen::Vector3d& d) {
  const Eigen::Matrix3d metric = face_metric(surface, fields, face);
  const double q = d.normalized().dot(metric * d.normalized());
  return q > 0 ? 1.0 / std::sqrt(q) : std::numeric_limits<double>::infinity();
}

std::vector<double> quad_fit_errors(const FitErrorInputs& in, const FitErrorOptions& options) {
  if (!in.quads || !in.surface || !in.fields)
    throw InvalidInput("fit error: the quads, the surface and the fields are all needed");
  const QuadMesh& quads = *in.quads;
  const Surface& surface = *in.surface;
  const FieldResult& fields = *in.fields;
  const size_t ne = surface.mesh.n_edges(), nf = surface.mesh.n_faces();
  if (fields.frames.angle.size() != ne || fields.sizes.log_mu.size() != ne || fields.sizes.log_eta.size() != ne)
    throw InvalidInput("fit error: the field has " + std::to_string(fields.frames.angle.size()) +
                       " frames and " + std::to_string(fields.sizes.log_mu.size()) + " sizes for " +
                       std::to_string(ne) + " surface edges");
  const bool use_charts = in.param && in.quad_chart && in.quad_chart->size() == quads.n_faces() &&
                          in.param->face_chart.size() == nf && in.param->face_uv.size() == nf;

  std::unique_ptr<TriangleTree> own_tree;
  const TriangleTree* tree = in.surface_tree;
  if (!tree) {
    own_tree = std::make_unique<TriangleTree>(mesh_triangles(surface.mesh));
    tree = own_tree.get();
  }

  const int k = std::max(options.samples_per_side, 1);
  std::vector<double> errors(quads.n_faces(), std::numeric_limits<double>::quiet_NaN());
  for (auto f : quads.faces()) {
    std::vector<Eigen::Vector3d> p;
    for (auto v : f.vertices()) p.push_back(surface.to_unit.to_unit(to_eigen(quads.point(v))));
    if (p.size() != 4) continue;
    // The two pairs of opposite edges: a = (p0 p1, p3 p2), b = (p1 p2, p0 p3).
    const double la = 0.5 * ((p[1] - p[0]).norm() + (p[2] - p[3]).norm());
    const double lb = 0.5 * ((p[2] - p[1]).norm() + (p[3] - p[0]).norm());
    if (!(la > 0) || !(lb > 0)) continue;
    const Eigen::Vector3d da = ((p[1] - p[0]) + (p[2] - p[3])).normalized();
    const Eigen::Vector3d db = ((p[2] - p[1]) + (p[3] - p[0])).normalized();

    double ratio_ab = 0, ratio_ba = 0, along_a = 0, along_b = 0;
    int ratio_count = 0;
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        const double u = (i + 0.5) / k, v = (j + 0.5) / k;
        const Eigen::Vector3d x =
            (1 - u) * (1 - v) * p[0] + u * (1 - v) * p[1] + u * v * p[2] + (1 - u) * v * p[3];
        const ClosestHit hit = tree->closest(x);
        if (hit.index < 0) continue;
        const Eigen::Matrix3d metric = face_metric(surface, fields, hit.index);
        const double qa = da.dot(metric * da), qb = db.dot(metric * db);
        if (!(qa > 0) || !(qb > 0)) continue;
        // size along a / size along b = sqrt(qb / qa).
        ratio_ab += std::sqrt(qb / qa);
        ratio_ba += std::sqrt(qa / qb);
        ++ratio_count;
        if (use_charts && in.param->face_chart[hit.index] == (*in.quad_chart)[f.idx()]) {
          const Eigen::Vector3d su = chart_u_direction(surface, *in.param, hit.index);
          if (su.norm() > 0) {
            along_a += std::abs(da.dot(su.normalized()));
            along_b += std::abs(db.dot(su.normalized()));
          }
        }
      }
    if (ratio_count == 0) continue;
    // s = pair a unless the chart's u axis runs along pair b.
    const bool s_is_a = !(along_b > along_a);
    const double a_q = s_is_a ? la / lb : lb / la;
    const double b_q = (s_is_a ? ratio_ab : ratio_ba) / ratio_count;
    errors[f.idx()] = (a_q - b_q) / b_q;
  }
  return errors;
}

wavequad::v1::FitErrorReport summarize_fit_errors(const std::vector<double>& errors,
                                                  const FitErrorOptions& options) {
  std::vector<double> e, a;
  for (double x : errors)
    if (std::isfinite(x)) {
      e.push_back(x);
      a.push_back(std::abs(x));
    }
  wavequad::v1::FitErrorReport r;
  r.set_quads(e.size());
  *r.mutable_hist() = make_histogram(e, options.hist_lower, options.hist_bin, options.hist_bins);
  *r.mutable_error() = summarize(e);
  *r.mutable_abs_error() = summarize(a);
  return r;
}

}  // namespace wq
