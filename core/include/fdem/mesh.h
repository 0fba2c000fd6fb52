/* Meshes, in two stages.
 *
 * fdem_mesh is a plain tetrahedral mesh as a mesher or a file gives it: shared
 * nodes, tetrahedra, and named groups (physical groups) of surface triangles
 * and of tetrahedra.
 *
 * fdem_model is the FDEM discretization built from it (topology.c): inside the
 * breakable region every tetrahedron has its own corner nodes and every
 * internal face carries a crack element joining two coincident triangles;
 * elsewhere tetrahedra share nodes as in a plain continuum. Both cases come
 * from one rule: corners of neighbouring tetrahedra are merged (union-find)
 * across every internal face that is not a crack element.
 */
#ifndef FDEM_MESH_H
#define FDEM_MESH_H

#include <stdint.h>
#include <stdio.h>

#include "fdem/diagnostics.h"
#include "fdem/error.h"
#include "fdem/scene.h"

typedef struct fdem_mesh {
  int64_t n_nodes;
  double *xyz;            /* 3 per node */
  int64_t n_tets;
  int64_t *tets;          /* 4 node indices per tet */
  int32_t *tet_volume;    /* index into volume_names, -1 if in no named volume */
  int n_volumes;
  char (*volume_names)[FDEM_NAME_MAX];
  int64_t n_tris;         /* named surface triangles (one entry per group membership) */
  int64_t *tris;          /* 3 node indices per entry */
  int32_t *tri_surface;   /* index into surface_names */
  int n_surfaces;
  char (*surface_names)[FDEM_NAME_MAX];
  int64_t *node_tag;      /* a mesh file's tag of each node, NULL when generated (for messages) */
  int64_t *tet_tag;       /* and of each tet */
  double mesh_seconds;    /* time spent meshing or reading */
} fdem_mesh;

void fdem_mesh_free(fdem_mesh *m);
int fdem_mesh_find_surface(const fdem_mesh *m, const char *name); /* -1 if absent */
int fdem_mesh_find_volume(const fdem_mesh *m, const char *name);

/* Generates the scene's geometry with Gmsh (box, box_with_cavity). Gmsh keeps
 * process-wide state, so calls are serialized internally. */
fdem_status fdem_mesh_generate(const fdem_scene *scene, fdem_mesh *out, fdem_error *err);

/* Generates the scene's mesh and writes it as a Gmsh .msh 4.1 file. */
fdem_status fdem_mesh_export_msh(const fdem_scene *scene, const char *path, int binary, fdem_error *err);

/* Reads a Gmsh .msh 4.1 file, ASCII or binary. Errors name the line (ASCII)
 * or byte offset (binary) at fault. */
fdem_status fdem_mesh_read_msh(const char *path, fdem_mesh *out, fdem_error *err);

/* Builds the scene's mesh: generated, or read from its msh file. */
fdem_status fdem_mesh_for_scene(const fdem_scene *scene, fdem_mesh *out, fdem_error *err);

/* A face of a tetrahedron, its nodes ordered so the normal points out. */
typedef struct fdem_face {
  int64_t tet;
  int local;       /* 0..3: the face opposite local corner `local` */
  int interior;    /* a named surface's face between two tets (1), not on the mesh's boundary */
  int64_t node[3]; /* model node ids */
} fdem_face;

typedef struct fdem_crack_element {
  int64_t tet[2];       /* tet[0] is the side the normal points away from */
  int8_t local[2];      /* local face index in each tet */
  int8_t initial;       /* the scene's plane (initial crack or joint plane) it lies on, or -1 */
  int8_t open;          /* starts broken: on an initial crack or an open joint */
  int64_t node[2][3];   /* node[s][k]: side s, vertex k; node[0][k] and node[1][k] coincide at t = 0 */
} fdem_crack_element;

typedef struct fdem_model {
  int64_t n_nodes;
  double *x0, *y0, *z0;     /* reference coordinates (SoA) */
  int64_t *node_origin;     /* mesh node each model node was made from */
  /* The node pass's sum blocks (sim.c): block b is nodes [node_block_start[b],
   * node_block_start[b + 1]). Fixed blocks of 512 with initial insertion;
   * with adaptive insertion topology.c's numbering chunks, which hold every
   * copy of their mesh nodes, so that a group of tied copies is summed in
   * one block (and over MPI ranks owned by one rank). */
  int64_t n_node_blocks;
  int64_t *node_block_start;
#define FDEM_NODE_SUM_BLOCK 512
  int64_t n_tets;
  int64_t *tet;             /* 4 model nodes per tet, positively oriented */
  int64_t *tet_origin;      /* mesh tet index (tets are renumbered along a Z-order curve) */
  int32_t *tet_volume;
  uint8_t *tet_breakable;
  int64_t n_cracks;
  fdem_crack_element *cracks;
  int n_surfaces;
  char (*surface_names)[FDEM_NAME_MAX];
  int64_t *surface_offset;  /* faces of surface s: faces[surface_offset[s] .. surface_offset[s+1]) */
  fdem_face *faces;
  int n_volumes;
  char (*volume_names)[FDEM_NAME_MAX];
  int64_t n_boundary_faces; /* faces with one tetrahedron (outer and cavity walls) */
  fdem_face *boundary;      /* those faces, outward */
} fdem_model;

/* The local corners of face f of a tet, ordered outward. */
extern const int fdem_tet_face_corners[4][3];

/* Builds the FDEM topology. `breakable` (n_tets flags, in mesh order) marks
 * the tets that may break; NULL means the scene's breakable region. */
fdem_status fdem_model_build(const fdem_mesh *mesh, const fdem_scene *scene, fdem_model *out, fdem_error *err);
void fdem_model_free(fdem_model *m);
int fdem_model_find_surface(const fdem_model *m, const char *name);

/* Flags the tets of the scene's breakable region (n_tets bytes, mesh order). */
fdem_status fdem_breakable_flags(const fdem_mesh *mesh, const fdem_scene *scene, uint8_t *flags, fdem_error *err);

typedef struct fdem_mesh_stats {
  int64_t nodes, tets, crack_elements, boundary_faces, mesh_nodes;
  double breakable_fraction, size_min, size_max, size_mean, min_dihedral_deg, max_dihedral_deg;
  double volume, mesh_seconds, topology_seconds;
} fdem_mesh_stats;

void fdem_model_stats(const fdem_model *model, const fdem_mesh *mesh, fdem_mesh_stats *out);
/* The statistics as one JSON object (with per-surface face counts). */
void fdem_model_stats_write_json(const fdem_model *model, const fdem_mesh_stats *st, FILE *out);

#endif
