/* The canonical frame generated meshes are made in (mesh_frame.c), internal. */
#ifndef FDEM_MESH_FRAME_H
#define FDEM_MESH_FRAME_H

#include <stdint.h>

#include "fdem/scene.h"

/* Canonical coordinate i is sign[i] * (world[axis[i]] - shift[axis[i]]). */
typedef struct mesh_frame {
  int axis[3];
  double sign[3];
  double shift[3];
} mesh_frame;

void mesh_frame_for(const fdem_geometry *g, mesh_frame *f);
int mesh_frame_is_identity(const mesh_frame *f);
/* The geometry and a plane in the frame (the box centred, the cavity along z). */
void mesh_frame_geometry(const mesh_frame *f, const fdem_geometry *g, fdem_geometry *out);
void mesh_frame_plane(const mesh_frame *f, const fdem_initial_crack *ic, fdem_initial_crack *out);
/* n points (xyz, 3 each) from the frame back to the world, in place. */
void mesh_frame_to_world(const mesh_frame *f, double *xyz, int64_t n);
/* The world's box face (0..5: xmin, xmax, ymin, ymax, zmin, zmax) of the
 * frame's face on canonical_axis at side (0: min, 1: max). */
int mesh_frame_box_face(const mesh_frame *f, int canonical_axis, int side);

#endif
