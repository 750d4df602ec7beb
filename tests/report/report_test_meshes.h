#pragma once
// Quad meshes with known answers for the report tests.
#include <array>
#include <vector>

#include "core/mesh/surface.h"

namespace wq {

// The rectangle [0,sx] x [0,sy] in z = 0 as nx x ny quads, vertex (i, j) at
// index j (nx+1) + i, quad (i, j) CCW from (i, j).
inline QuadMesh make_quad_grid(int nx, int ny, double sx, double sy, double z = 0.0) {
  QuadMesh m;
  std::vector<QuadMesh::VertexHandle> v;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) v.push_back(m.add_vertex(QuadMesh::Point(sx * i / nx, sy * j / ny, z)));
  auto id = [&](int i, int j) { return v[j * (nx + 1) + i]; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      m.add_face(std::vector<QuadMesh::VertexHandle>{id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
  return m;
}

// The cube [-1/2, 1/2]^3, every side an n x n grid of quads, outward normals.
inline QuadMesh make_quad_cube(int n) {
  QuadMesh m;
  std::vector<std::array<int, 3>> keys;
  std::vector<QuadMesh::VertexHandle> handles;
  auto vertex = [&](int i, int j, int k) {
    for (size_t a = 0; a < keys.size(); ++a)
      if (keys[a] == std::array<int, 3>{i, j, k}) return handles[a];
    keys.push_back({i, j, k});
    handles.push_back(m.add_vertex(QuadMesh::Point(double(i) / n - 0.5, double(j) / n - 0.5, double(k) / n - 0.5)));
    return handles.back();
  };
  // Each side: a fixed axis at 0 or n, two running axes ordered so that
  // (u x v) points outward.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          std::array<std::array<int, 2>, 4> uv = {{{a, b}, {a + 1, b}, {a + 1, b + 1}, {a, b + 1}}};
          if (side == 0) std::swap(uv[1], uv[3]);
          std::vector<QuadMesh::VertexHandle> face;
          for (auto [u, v] : uv) {
            std::array<int, 3> c{};
            c[axis] = side * n;
            c[u_axis] = u;
            c[v_axis] = v;
            face.push_back(vertex(c[0], c[1], c[2]));
          }
          m.add_face(face);
        }
    }
  return m;
}

// The same grid as triangles (each quad split along (i,j)-(i+1,j+1)).
inline TriMesh make_tri_grid(int nx, int ny, double sx, double sy, double z = 0.0) {
  TriMesh m;
  std::vector<TriMesh::VertexHandle> v;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) v.push_back(m.add_vertex(TriMesh::Point(sx * i / nx, sy * j / ny, z)));
  auto id = [&](int i, int j) { return v[j * (nx + 1) + i]; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.add_face(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.add_face(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

}  // namespace wq
