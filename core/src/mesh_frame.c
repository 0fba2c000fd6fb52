/* The frame a generated mesh is made in: the box centred on the origin and,
 * when a cylindrical cavity runs along a coordinate axis, that axis along +z.
 *
 * Gmsh meshes what it is given where it is given it: the same box moved by
 * (1000, -500, 20) m, or the same cavity along x instead of z, came out as
 * other meshes, and the coarse seed case's breakdown pressure moved by 10-20%
 * (a review, 2026-12-24) with nothing physical changed. Meshing in one canonical frame and
 * carrying the nodes back makes the mesh follow the model: moved, its
 * coordinates are the canonical ones plus the shift (to rounding); turned
 * from one coordinate axis to another, they are the same numbers permuted,
 * exactly. The frame is a signed permutation of the axes and a shift, so
 * nothing is rotated by a rounded angle, and with the box at the origin and
 * the cavity along z it is the identity (the seed case's mesh is unchanged).
 */
#include <math.h>
#include <string.h>

#include "mesh_frame.h"

static void to_frame(const mesh_frame *f, const double w[3], double c[3], int is_direction)
{
  for (int i = 0; i < 3; i++) c[i] = f->sign[i] * (w[f->axis[i]] - (is_direction ? 0 : f->shift[f->axis[i]]));
}

void mesh_frame_for(const fdem_geometry *g, mesh_frame *f)
{
  /* Canonical axis i is world axis (k + 1 + i) % 3 for i < 2 and k for i = 2
   * (a cyclic permutation: a rotation), the first and last signed by the
   * cavity's direction s, so that the determinant stays +1. */
  int k = 2;
  double s = 1;
  const double *a = g->cavity_axis;
  if (g->type == FDEM_GEOM_BOX_WITH_CAVITY && g->cavity_shape == FDEM_CAVITY_CYLINDER)
    for (int d = 0; d < 3; d++)
      if (fabs(a[d]) == 1 && a[(d + 1) % 3] == 0 && a[(d + 2) % 3] == 0) k = d, s = a[d];
  f->axis[0] = (k + 1) % 3, f->axis[1] = (k + 2) % 3, f->axis[2] = k;
  f->sign[0] = 1, f->sign[1] = s, f->sign[2] = s;
  memcpy(f->shift, g->center, sizeof f->shift);
}

int mesh_frame_is_identity(const mesh_frame *f)
{
  int same = 1;
  for (int i = 0; i < 3; i++) same &= f->axis[i] == i && f->sign[i] == 1 && f->shift[i] == 0;
  return same;
}

void mesh_frame_geometry(const mesh_frame *f, const fdem_geometry *g, fdem_geometry *out)
{
  *out = *g;
  for (int i = 0; i < 3; i++) out->size[i] = g->size[f->axis[i]], out->center[i] = 0;
  to_frame(f, g->cavity_center, out->cavity_center, 0);
  to_frame(f, g->cavity_axis, out->cavity_axis, 1);
}

void mesh_frame_plane(const mesh_frame *f, const fdem_initial_crack *ic, fdem_initial_crack *out)
{
  *out = *ic;
  to_frame(f, ic->center, out->center, 0);
  to_frame(f, ic->normal, out->normal, 1);
}

void mesh_frame_to_world(const mesh_frame *f, double *xyz, int64_t n)
{
  if (mesh_frame_is_identity(f)) return; /* not even + 0.0, which turns -0.0 into 0.0 */
  for (int64_t p = 0; p < n; p++) {
    double c[3] = {xyz[3 * p], xyz[3 * p + 1], xyz[3 * p + 2]};
    for (int i = 0; i < 3; i++) xyz[3 * p + f->axis[i]] = f->sign[i] * c[i] + f->shift[f->axis[i]];
  }
}

int mesh_frame_box_face(const mesh_frame *f, int canonical_axis, int side)
{
  int world_side = f->sign[canonical_axis] > 0 ? side : 1 - side;
  return 2 * f->axis[canonical_axis] + world_side;
}
