#pragma once
// A super-quadric particle against a closed triangle mesh (the blade): the triangle search of
// contact/superquadric_triangle.hpp on each candidate, then the rule that keeps one contact per
// genuine mesh feature, as the sphere contacts of contact/blade_grid.hpp do.
#include <cstdint>
#include <vector>

#include "wearstep/contact/shape_contact.hpp"
#include "wearstep/core/contact_counters.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/geometry/mesh_adjacency.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep {

// Triangles around each vertex of a mesh, and what of each triangle depends on the mesh alone,
// built once per mesh (rebuild it whenever a vertex moves).
struct MeshAdjacency {
  VertexTriangles around;                // triangles around each vertex (geometry/mesh_adjacency.hpp)
  std::vector<Vec3> normal;              // unit normal of each triangle
  // Per triangle: bit k set if edge k (ab, bc, ca) lies between coplanar triangles, bit 3 + k if
  // vertex k lies inside a flat region (those features are never searched: see below).
  std::vector<std::uint8_t> flat;
  // Per triangle edge (3 t + k): the angle from the triangle's normal, turning across the edge,
  // to the other triangle's normal there (the edge's normal cone); <= 0 for a concave edge.
  std::vector<double> edge_cone_rad;
};
MeshAdjacency build_mesh_adjacency(const MatrixX3d& V, const MatrixX3i& F);

struct SuperquadricMeshContact {
  std::int32_t triangle = -1;  // owner: lowest triangle index among the merged candidates
  TriangleFeature feature = TriangleFeature::face;
  ShapeContact contact;
};

// Super-quadric against a closed, outward-oriented triangle mesh, in the mesh's frame. The rule
// mirrors BladeGrid::find: a flat face made of many coplanar triangles gives one contact, a
// genuine (convex) edge or corner one contact.
//  1. Each candidate triangle (the list from a broad phase; nullptr = all triangles) whose box
//     and plane come within the particle's bounding radius gives superquadric_triangle_contact,
//     except that edges between coplanar triangles and vertices inside a flat region are not
//     searched (a contact there is never genuine: it is a neighbour's face contact).
//  2. A feature counts only if it is genuine. An edge is searched over its normal cone only
//     (MeshAdjacency::edge_cone_rad), so the fake edge between coplanar triangles, whose cone is
//     empty, is never a candidate, and an edge contact (inside the cone, its support point on the
//     segment) is genuine, as a sphere's closest point on an edge is (its vertices need not be
//     extreme: on a ridge worn deeper in one place than on either side they are saddles). A
//     vertex is genuine where it is extreme for the mesh around it along the normal: no vertex w
//     of a triangle around it lies further along n, n . (w - v) <= 1e-3 |w - v| (a slope of
//     0.06 degrees: a worn mesh is wavy). Each triangle reports the least overlap among its
//     genuine features (not its least overlap, if that is genuine).
//  3. Genuine candidates whose normals agree within 1e-6 rad and that either lie within 1e-6 of
//     the bounding radius of each other or have features sharing a mesh vertex (a vertex on the
//     edge that carries the contact) are merged. The same mesh feature seen from several
//     triangles is owned by the lowest triangle index, with its values; between different
//     features the deeper one speaks for the contact (within 1e-9 relative: face before edge
//     before vertex, then the lower triangle).
//  4. Then, as for spheres, a candidate whose normal is within 25 degrees of a kept contact's is
//     the same contact: the deeper of the two is kept, with its triangle and values (a particle
//     over a shallow crease of a worn surface would otherwise feel it two or three times).
// Candidates are visited in the given order (pass them sorted, as the grid does, for results
// that do not depend on the broad phase). Writes at most max_out contacts sorted by triangle and
// returns their number; throws Error if more would be needed. No allocation. factors: A's
// (superquadric_factors), or nullptr to compute them here.
int superquadric_mesh_contacts(const SuperQuadric& A, const Vec3& x_m, const Quat& q, const MatrixX3d& V,
                               const MatrixX3i& F, const MeshAdjacency& adjacency, const std::int32_t* candidates,
                               int n_candidates, SuperquadricMeshContact* out, int max_out,
                               const ShapeContactOptions& options = {}, ContactCounters* counters = nullptr,
                               const ShapeFactors* factors = nullptr);

}  // namespace wearstep
