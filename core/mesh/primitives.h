#pragma once
// Procedural triangle meshes with known geometry and topology, for the
// analytic tests of every stage (flat square, annulus, cube, capped cylinder,
// sphere, torus), and the Surface wrappers the tests feed to the stages.
#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/mesh/surface.h"

namespace wq {

// Builds a TriMesh from points and CCW triangles (indices into points).
// Every point must be used; throws InvalidInput naming the triangle that
// OpenMesh refuses (non-manifold or inconsistently oriented).
TriMesh mesh_from_triangles(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::array<int, 3>>& triangles);

// The rectangle [0,size_x] x [0,size_y] in z = 0, nx x ny cells, each cut
// into two triangles. alternate_diagonals flips every other cell's diagonal
// (a less directional triangulation). Normal +z.
TriMesh make_grid(int nx, int ny, double size_x = 1.0, double size_y = 1.0,
                  bool alternate_diagonals = false);

// The annulus r_inner <= r <= r_outer in z = 0, n_radial x n_around cells.
// Normal +z.
TriMesh make_annulus(double r_inner, double r_outer, int n_radial, int n_around);

// The axis-aligned cube [-side/2, side/2]^3, each face an n x n grid.
// Outward normals.
TriMesh make_cube(int n, double side = 1.0);

// The sphere of the given radius around the origin: the n x n cube grid
// projected radially (no poles, near-uniform triangles). Outward normals.
TriMesh make_sphere(int n, double radius = 1.0);

// The torus around the z axis with tube centre radius R and tube radius r,
// n_major cells around z and n_minor around the tube. Outward normals.
TriMesh make_torus(double R, double r, int n_major, int n_minor);

// The closed cylinder of the given radius along z, z in [0, height], with
// flat caps: n_around cells around, n_height along the axis, n_cap_rings
// concentric rings on each cap. Outward normals.
TriMesh make_cylinder(double radius, double height, int n_around, int n_height,
                      int n_cap_rings);

// Wraps a mesh as the pipeline's Surface: centred on its bounding-box centre
// and scaled to bounding-box diagonal 1, with identity index maps.
Surface make_surface(TriMesh mesh);

// Wraps a mesh as a Surface keeping its coordinates (identity similarity),
// for tests that need exact positions; identity index maps.
Surface surface_as_is(TriMesh mesh);

}  // namespace wq
