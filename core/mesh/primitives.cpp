#include "core/mesh/primitives.h"

#include <cmath>
#include <map>
#include <string>

#include "core/common/errors.h"

namespace wq {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Grid points keyed by integer coordinates, so faces sharing a boundary
// share vertices (cube, sphere).
struct PointIndex {
  std::map<std::array<int, 3>, int> index;
  std::vector<Eigen::Vector3d> points;
  int get(const std::array<int, 3>& key, const Eigen::Vector3d& p) {
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    int id = static_cast<int>(points.size());
    index.emplace(key, id);
    points.push_back(p);
    return id;
  }
};

void add_quad(std::vector<std::array<int, 3>>& tris, int a, int b, int c, int d, bool flip_diag) {
  // CCW quad a b c d.
  if (!flip_diag) {
    tris.push_back({a, b, c});
    tris.push_back({a, c, d});
  } else {
    tris.push_back({a, b, d});
    tris.push_back({b, c, d});
  }
}

// The six faces of the cube grid [0,n]^3, as integer-keyed points.
void cube_grid(int n, PointIndex& pts, std::vector<std::array<int, 3>>& tris) {
  for (int axis = 0; axis < 3; ++axis) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      auto vid = [&](int u, int v) {
        std::array<int, 3> key{};
        key[axis] = side * n;
        key[b] = u;
        key[c] = v;
        return pts.get(key, Eigen::Vector3d(key[0], key[1], key[2]));
      };
      for (int u = 0; u < n; ++u)
        for (int v = 0; v < n; ++v) {
          // e_b x e_c = e_axis: CCW in (u, v) is outward on the far side.
          int p00 = vid(u, v), p10 = vid(u + 1, v), p11 = vid(u + 1, v + 1), p01 = vid(u, v + 1);
          if (side == 1)
            add_quad(tris, p00, p10, p11, p01, false);
          else
            add_quad(tris, p00, p01, p11, p10, false);
        }
    }
  }
}

}  // namespace

TriMesh mesh_from_triangles(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::array<int, 3>>& triangles) {
  TriMesh m;
  std::vector<TriMesh::VertexHandle> vh;
  vh.reserve(points.size());
  for (const auto& p : points) vh.push_back(m.add_vertex(to_om(p)));
  for (size_t t = 0; t < triangles.size(); ++t) {
    const auto& tri = triangles[t];
    for (int k = 0; k < 3; ++k)
      if (tri[k] < 0 || tri[k] >= static_cast<int>(points.size()))
        throw InvalidInput("triangle " + std::to_string(t) + " uses vertex " +
                           std::to_string(tri[k]) + ", out of range (" +
                           std::to_string(points.size()) + " points)");
    auto f = m.add_face(vh[tri[0]], vh[tri[1]], vh[tri[2]]);
    if (!f.is_valid())
      throw InvalidInput("triangle " + std::to_string(t) +
                         " is non-manifold or inconsistently oriented");
  }
  for (auto v : m.vertices())
    if (m.is_isolated(v))
      throw InvalidInput("point " + std::to_string(v.idx()) + " is used by no triangle");
  return m;
}

TriMesh make_grid(int nx, int ny, double size_x, double size_y, bool alternate_diagonals) {
  if (nx < 1 || ny < 1) throw InvalidInput("make_grid: nx and ny must be at least 1");
  std::vector<Eigen::Vector3d> pts;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) pts.emplace_back(size_x * i / nx, size_y * j / ny, 0.0);
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  std::vector<std::array<int, 3>> tris;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      add_quad(tris, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1),
               alternate_diagonals && ((i + j) % 2 == 1));
  return mesh_from_triangles(pts, tris);
}

TriMesh make_annulus(double r_inner, double r_outer, int n_radial, int n_around) {
  if (!(r_inner > 0) || !(r_outer > r_inner) || n_radial < 1 || n_around < 3)
    throw InvalidInput("make_annulus: need 0 < r_inner < r_outer, n_radial >= 1, n_around >= 3");
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= n_radial; ++i) {
    double r = r_inner + (r_outer - r_inner) * i / n_radial;
    for (int j = 0; j < n_around; ++j) {
      double t = 2 * kPi * j / n_around;
      pts.emplace_back(r * std::cos(t), r * std::sin(t), 0.0);
    }
  }
  auto id = [&](int i, int j) { return i * n_around + (j % n_around); };
  std::vector<std::array<int, 3>> tris;
  for (int i = 0; i < n_radial; ++i)
    for (int j = 0; j < n_around; ++j)
      add_quad(tris, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1), (i + j) % 2 == 1);
  return mesh_from_triangles(pts, tris);
}

TriMesh make_cube(int n, double side) {
  if (n < 1) throw InvalidInput("make_cube: n must be at least 1");
  PointIndex pts;
  std::vector<std::array<int, 3>> tris;
  cube_grid(n, pts, tris);
  for (auto& p : pts.points) p = (p / n - Eigen::Vector3d::Constant(0.5)) * side;
  return mesh_from_triangles(pts.points, tris);
}

TriMesh make_sphere(int n, double radius) {
  if (n < 1) throw InvalidInput("make_sphere: n must be at least 1");
  PointIndex pts;
  std::vector<std::array<int, 3>> tris;
  cube_grid(n, pts, tris);
  for (auto& p : pts.points) {
    // Equal-angle cube map: tan spreads the points evenly over the sphere.
    Eigen::Vector3d q = p / n * 2.0 - Eigen::Vector3d::Ones();
    for (int k = 0; k < 3; ++k) q[k] = std::tan(q[k] * kPi / 4);
    p = q.normalized() * radius;
  }
  return mesh_from_triangles(pts.points, tris);
}

TriMesh make_torus(double R, double r, int n_major, int n_minor) {
  if (!(r > 0) || !(R > r) || n_major < 3 || n_minor < 3)
    throw InvalidInput("make_torus: need 0 < r < R, n_major >= 3, n_minor >= 3");
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n_major; ++i) {
    double u = 2 * kPi * i / n_major;
    for (int j = 0; j < n_minor; ++j) {
      double v = 2 * kPi * j / n_minor;
      double rho = R + r * std::cos(v);
      pts.emplace_back(rho * std::cos(u), rho * std::sin(u), r * std::sin(v));
    }
  }
  auto id = [&](int i, int j) { return (i % n_major) * n_minor + (j % n_minor); };
  std::vector<std::array<int, 3>> tris;
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j)
      // d/du x d/dv points outward for this parameterization.
      add_quad(tris, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1), false);
  return mesh_from_triangles(pts, tris);
}

TriMesh make_cylinder(double radius, double height, int n_around, int n_height,
                      int n_cap_rings) {
  if (!(radius > 0) || !(height > 0) || n_around < 3 || n_height < 1 || n_cap_rings < 1)
    throw InvalidInput("make_cylinder: need radius, height > 0, n_around >= 3, n_height >= 1, "
                       "n_cap_rings >= 1");
  std::vector<Eigen::Vector3d> pts;
  auto ring_point = [&](double rr, int j, double z) {
    double t = 2 * kPi * j / n_around;
    return Eigen::Vector3d(rr * std::cos(t), rr * std::sin(t), z);
  };
  // Side rings 0..n_height.
  for (int i = 0; i <= n_height; ++i)
    for (int j = 0; j < n_around; ++j) pts.push_back(ring_point(radius, j, height * i / n_height));
  auto side = [&](int i, int j) { return i * n_around + (j % n_around); };
  std::vector<std::array<int, 3>> tris;
  for (int i = 0; i < n_height; ++i)
    for (int j = 0; j < n_around; ++j)
      add_quad(tris, side(i, j), side(i, j + 1), side(i + 1, j + 1), side(i + 1, j), false);
  // Caps: inner rings k = 1..n_cap_rings-1 (radius shrinking), then a centre.
  for (int cap = 0; cap < 2; ++cap) {
    const double z = cap == 0 ? 0.0 : height;
    const int outer_ring = cap == 0 ? 0 : n_height;
    std::vector<std::vector<int>> rings{{}};
    for (int j = 0; j < n_around; ++j) rings[0].push_back(side(outer_ring, j));
    for (int k = 1; k < n_cap_rings; ++k) {
      rings.emplace_back();
      double rr = radius * (n_cap_rings - k) / n_cap_rings;
      for (int j = 0; j < n_around; ++j) {
        rings.back().push_back(static_cast<int>(pts.size()));
        pts.push_back(ring_point(rr, j, z));
      }
    }
    const int centre = static_cast<int>(pts.size());
    pts.emplace_back(0.0, 0.0, z);
    for (size_t k = 0; k + 1 < rings.size(); ++k)
      for (int j = 0; j < n_around; ++j) {
        int a = rings[k][j], b = rings[k][(j + 1) % n_around];
        int c = rings[k + 1][(j + 1) % n_around], d = rings[k + 1][j];
        // Seen from outside the bottom cap (from -z) the ring order is CW.
        if (cap == 1)
          add_quad(tris, a, b, c, d, false);
        else
          add_quad(tris, a, d, c, b, false);
      }
    const auto& last = rings.back();
    for (int j = 0; j < n_around; ++j) {
      int a = last[j], b = last[(j + 1) % n_around];
      if (cap == 1)
        tris.push_back({a, b, centre});
      else
        tris.push_back({a, centre, b});
    }
  }
  return mesh_from_triangles(pts, tris);
}

namespace {
Surface wrap(TriMesh mesh, const Similarity& sim) {
  Surface s;
  for (auto v : mesh.vertices()) mesh.set_point(v, to_om(sim.to_unit(to_eigen(mesh.point(v)))));
  s.mesh = std::move(mesh);
  s.to_unit = sim;
  const int nv = static_cast<int>(s.mesh.n_vertices()), nf = static_cast<int>(s.mesh.n_faces());
  s.vertex_of_input.resize(nv);
  s.input_vertex_of.resize(nv);
  s.input_face_of.resize(nf);
  for (int i = 0; i < nv; ++i) s.vertex_of_input[i] = s.input_vertex_of[i] = i;
  for (int i = 0; i < nf; ++i) s.input_face_of[i] = i;
  return s;
}
}  // namespace

Surface make_surface(TriMesh mesh) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (auto v : mesh.vertices()) {
    Eigen::Vector3d p = to_eigen(mesh.point(v));
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Similarity sim;
  if (mesh.n_vertices() > 0) {
    sim.center = 0.5 * (lo + hi);
    double diag = (hi - lo).norm();
    if (!(diag > 0)) throw InvalidInput("make_surface: the mesh has zero extent");
    sim.scale = 1.0 / diag;
  }
  return wrap(std::move(mesh), sim);
}

Surface surface_as_is(TriMesh mesh) { return wrap(std::move(mesh), Similarity{}); }

}  // namespace wq
