/* Geometry builders on Gmsh's C API: a box, optionally with a cylindrical or
 * spherical cavity, meshed with a size graded away from the cavity wall.
 *
 * Gmsh holds its model and options in process-wide state, so one mutex
 * serializes every use of it; this is the core's only process-wide object,
 * and it exists because Gmsh's state is. Gmsh runs single-threaded here so
 * that the same scene always gives the same mesh.
 */
#include <gmshc.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "fdem/mesh.h"
#include "gmsh_extract.h"
#include "mesh_frame.h"
#include "scene_internal.h"

static pthread_mutex_t gmsh_lock = PTHREAD_MUTEX_INITIALIZER;
/* Gmsh applies General.NumThreads with omp_set_num_threads() on the calling
 * thread, which would leave the simulation after it on one thread: begin
 * returns the caller's setting and end puts it back. */
int gmsh_session_begin(void)
{
  pthread_mutex_lock(&gmsh_lock);
  int caller_threads = 1;
#ifdef _OPENMP
  caller_threads = omp_get_max_threads();
#endif
  int ierr = 0;
  gmshInitialize(0, NULL, 0, &ierr);
  gmshOptionSetNumber("General.Terminal", 0, &ierr);
  gmshOptionSetNumber("General.AbortOnError", 0, &ierr);
  gmshOptionSetNumber("General.NumThreads", 1, &ierr);
  gmshLoggerStart(&ierr);
  return caller_threads;
}

void gmsh_session_end(int caller_threads)
{
  int ierr = 0;
  gmshLoggerStop(&ierr);
  gmshFinalize(&ierr);
#ifdef _OPENMP
  omp_set_num_threads(caller_threads);
#else
  (void)caller_threads;
#endif
  pthread_mutex_unlock(&gmsh_lock);
}

fdem_status gmsh_failure(fdem_error *err, const char *what)
{
  char *msg = NULL;
  int ierr = 0;
  gmshLoggerGetLastError(&msg, &ierr);
  fdem_status st = fdem_fail(err, FDEM_ERR_MESH, "Gmsh failed while %s: %s", what,
                             msg && msg[0] ? msg : "no message");
  gmshFree(msg);
  return st;
}


static fdem_status add_group(int dim, int *tags, size_t n, const char *name, fdem_error *err)
{
  if (n == 0) return FDEM_OK;
  int ierr = 0;
  int g = gmshModelAddPhysicalGroup(dim, tags, n, -1, &ierr);
  if (ierr) return gmsh_failure(err, "adding a physical group");
  gmshModelSetPhysicalName(dim, g, name, &ierr);
  if (ierr) return gmsh_failure(err, "naming a physical group");
  return FDEM_OK;
}

/* The model's volumes (up to 64 tags) and the surfaces of their combined
 * boundary (dim, tag pairs; free with gmshFree). */
#define MAX_PIECES 512 /* volumes, and surfaces per named group: joint planes cut the rock into pieces */
static fdem_status volumes_and_boundary(int vol_tags[MAX_PIECES], size_t *nvt, int **bnd, size_t *nb, fdem_error *err)
{
  int ierr = 0, *vols = NULL;
  size_t nv = 0;
  gmshModelGetEntities(&vols, &nv, 3, &ierr);
  if (ierr || nv == 0) return gmsh_failure(err, "listing volumes");
  if (nv / 2 > MAX_PIECES) {
    gmshFree(vols);
    return fdem_fail(err, FDEM_ERR_MESH, "/joints: the planes cut the rock into %zu pieces, more than the %d fdem meshes",
                     nv / 2, MAX_PIECES);
  }
  *nvt = 0;
  for (size_t i = 0; i + 1 < nv; i += 2) vol_tags[(*nvt)++] = vols[i + 1];
  gmshModelGetBoundary(vols, nv, bnd, nb, 1, 0, 0, &ierr);
  gmshFree(vols);
  if (ierr) return gmsh_failure(err, "finding boundary surfaces");
  return FDEM_OK;
}

/* Sorts the boundary surfaces of the cut box into the named groups by where
 * their bounding boxes and centres of mass lie. */
static int in_list(int tag, const int *list, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (list[i] == tag) return 1;
  return 0;
}

static fdem_status name_surfaces(const fdem_geometry *g, const mesh_frame *frame, const int *skip, size_t n_skip,
                                  fdem_error *err)
{
  int ierr = 0, *bnd = NULL, vol_tags[MAX_PIECES];
  size_t nb = 0, nvt = 0;
  fdem_status found = volumes_and_boundary(vol_tags, &nvt, &bnd, &nb, err);
  if (found != FDEM_OK) return found;

  static const size_t cap = MAX_PIECES;
  int face[6][MAX_PIECES], nface[6] = {0}, wall[MAX_PIECES], nwall = 0, ends[MAX_PIECES], nends = 0, outer[MAX_PIECES],
      nouter = 0, cav[MAX_PIECES], ncav = 0, overflow = 0;
  /* OpenCASCADE pads bounding boxes by about 1e-7 m: a face is flat along k when
   * its box is thinner than this. */
  double tol = 1e-5 * fmax(g->size[0], fmax(g->size[1], g->size[2]));
  for (size_t i = 0; i + 1 < nb; i += 2) {
    int tag = abs(bnd[i + 1]);
    if (in_list(tag, skip, n_skip)) continue; /* an embedded initial crack */
    double lo[3], hi[3];
    gmshModelGetBoundingBox(2, tag, &lo[0], &lo[1], &lo[2], &hi[0], &hi[1], &hi[2], &ierr);
    int placed = 0;
    for (int k = 0; k < 3 && !placed; k++) {
      double blo = g->center[k] - g->size[k] / 2, bhi = g->center[k] + g->size[k] / 2;
      if (hi[k] - lo[k] > tol) continue;
      int side = fabs(lo[k] - blo) < 10 * tol ? 0 : fabs(lo[k] - bhi) < 10 * tol ? 1 : -1;
      if (side < 0) continue;
      int w = mesh_frame_box_face(frame, k, side); /* the world's face: the names are the scene's */
      if ((size_t)nface[w] < cap) face[w][nface[w]++] = tag;
      if ((size_t)nouter < cap) outer[nouter++] = tag;
      else overflow = 1;
      placed = 1;
    }
    if (placed) continue;
    if ((size_t)ncav < cap) cav[ncav++] = tag;
    else overflow = 1;
    double c[3];
    gmshModelOccGetCenterOfMass(2, tag, &c[0], &c[1], &c[2], &ierr);
    double s = 0;
    for (int k = 0; k < 3; k++) s += (c[k] - g->cavity_center[k]) * g->cavity_axis[k];
    int is_end = g->cavity_shape == FDEM_CAVITY_CYLINDER && fabs(fabs(s) - g->cavity_length / 2) < 1e-3 * g->cavity_length;
    if (is_end && (size_t)nends < cap) ends[nends++] = tag;
    else if (!is_end && (size_t)nwall < cap) wall[nwall++] = tag;
  }
  gmshFree(bnd);
  if (overflow)
    return fdem_fail(err, FDEM_ERR_MESH, "/joints: the planes cut the model's surfaces into more than %d pieces", MAX_PIECES);
  static const char *const names[6] = {"box_xmin", "box_xmax", "box_ymin", "box_ymax", "box_zmin", "box_zmax"};
  fdem_status st = FDEM_OK;
  for (int f = 0; f < 6 && st == FDEM_OK; f++) st = add_group(2, face[f], (size_t)nface[f], names[f], err);
  if (st == FDEM_OK) st = add_group(2, outer, (size_t)nouter, "outer", err);
  if (st == FDEM_OK) st = add_group(2, wall, (size_t)nwall, "cavity_wall", err);
  if (st == FDEM_OK) st = add_group(2, ends, (size_t)nends, "cavity_ends", err);
  if (st == FDEM_OK) st = add_group(2, cav, (size_t)ncav, "cavity", err);
  if (st == FDEM_OK) st = add_group(3, vol_tags, nvt, FDEM_GENERATED_VOLUME_NAME, err);
  if (st == FDEM_OK && g->type == FDEM_GEOM_BOX_WITH_CAVITY && ncav == 0)
    st = fdem_fail(err, FDEM_ERR_MESH, "the cavity cut left no cavity surface");
  return st;
}

/* Sizes graded from the cavity and the initial cracks (size_near there). */
static fdem_status set_sizes(const fdem_scene *s, const int *disc_tags, size_t n_disc, fdem_error *err)
{
  int ierr = 0;
  const fdem_mesh_params *m = &s->mesh;
  gmshOptionSetNumber("Mesh.MeshSizeExtendFromBoundary", 0, &ierr);
  gmshOptionSetNumber("Mesh.MeshSizeFromPoints", 0, &ierr);
  gmshOptionSetNumber("Mesh.MeshSizeFromCurvature", 0, &ierr);
  gmshOptionSetNumber("Mesh.MeshSizeMin", m->size_near, &ierr);
  gmshOptionSetNumber("Mesh.MeshSizeMax", m->size_far, &ierr);
  gmshOptionSetNumber("Mesh.Algorithm3D", m->hxt ? 10 : 1, &ierr);
  gmshOptionSetNumber("Mesh.Optimize", m->optimize ? 1 : 0, &ierr);
  /* Netgen's optimizer removes the slivers that Delaunay leaves; a sliver's
   * tiny altitude would set the stable time step for the whole mesh. */
  gmshOptionSetNumber("Mesh.OptimizeNetgen", m->optimize ? 1 : 0, &ierr);
  /* Optimize every tet of quality below 0.5 (Gmsh default 0.3 leaves slivers). */
  gmshOptionSetNumber("Mesh.OptimizeThreshold", 0.5, &ierr);
  if (ierr) return gmsh_failure(err, "setting mesh options");
  if ((s->geometry.type != FDEM_GEOM_BOX_WITH_CAVITY && n_disc == 0) || m->size_near == m->size_far) return FDEM_OK;

  int *cav = NULL;
  size_t ncav = 0;
  int *groups = NULL;
  size_t ng = 0;
  gmshModelGetPhysicalGroups(&groups, &ng, 2, &ierr);
  double surf[2 * MAX_PIECES];
  size_t nsurf = 0, cap = sizeof surf / sizeof *surf;
  for (size_t i = 0; i + 1 < ng; i += 2) {
    char *name = NULL;
    gmshModelGetPhysicalName(2, groups[i + 1], &name, &ierr);
    if (name && !strcmp(name, "cavity")) {
      gmshModelGetEntitiesForPhysicalGroup(2, groups[i + 1], &cav, &ncav, &ierr);
      for (size_t j = 0; j < ncav && nsurf < cap; j++) surf[nsurf++] = cav[j];
      gmshFree(cav);
    }
    gmshFree(name);
  }
  gmshFree(groups);
  if (nsurf + n_disc > cap) return fdem_fail(err, FDEM_ERR_MESH, "/joints: more plane pieces than the %zu the size field takes", cap);
  for (size_t j = 0; j < n_disc; j++) surf[nsurf++] = disc_tags[j];
  int dist = gmshModelMeshFieldAdd("Distance", -1, &ierr);
  gmshModelMeshFieldSetNumbers(dist, "SurfacesList", surf, nsurf, &ierr);
  /* Enough samples on the cavity faces that the distance is smooth at the
   * near size. */
  gmshModelMeshFieldSetNumber(dist, "NumPointsPerCurve", 100, &ierr);
  int thr = gmshModelMeshFieldAdd("Threshold", -1, &ierr);
  gmshModelMeshFieldSetNumber(thr, "InField", dist, &ierr);
  gmshModelMeshFieldSetNumber(thr, "SizeMin", m->size_near, &ierr);
  gmshModelMeshFieldSetNumber(thr, "SizeMax", m->size_far, &ierr);
  gmshModelMeshFieldSetNumber(thr, "DistMin", m->grading_start, &ierr);
  gmshModelMeshFieldSetNumber(thr, "DistMax", m->grading_end, &ierr);
  gmshModelMeshFieldSetAsBackgroundMesh(thr, &ierr);
  if (ierr) return gmsh_failure(err, "setting the size field");
  return FDEM_OK;
}

/* A disc along z with two loading strips: the rim is cut by the planes
 * y = +-R cos(alpha), so that the two caps' curved faces are surfaces of their
 * own; the caps stay part of the rock (fragment, not cut: one conforming mesh). */
static fdem_status build_disc(const fdem_geometry *g, fdem_error *err)
{
  int ierr = 0;
  double R = g->disc_radius, t = g->size[2], yc = R * cos(g->disc_strip_half_angle);
  const double *c = g->center;
  int disc = gmshModelOccAddCylinder(c[0], c[1], c[2] - t / 2, 0, 0, t, R, -1, 2 * M_PI, &ierr);
  int top = gmshModelOccAddBox(c[0] - R, c[1] + yc, c[2] - t, 2 * R, R, 2 * t, -1, &ierr);
  int bottom = gmshModelOccAddBox(c[0] - R, c[1] - yc - R, c[2] - t, 2 * R, R, 2 * t, -1, &ierr);
  if (ierr) return gmsh_failure(err, "adding the disc");
  int obj[2] = {3, disc}, tl[4] = {3, top, 3, bottom};
  int *out = NULL, **map = NULL;
  size_t nout = 0, *map_n = NULL, map_nn = 0;
  gmshModelOccFragment(obj, 2, tl, 4, &out, &nout, &map, &map_n, &map_nn, -1, 1, 1, &ierr);
  for (size_t i = 0; i < map_nn; i++) gmshFree(map[i]);
  gmshFree(map);
  gmshFree(map_n);
  gmshFree(out);
  if (ierr) return gmsh_failure(err, "cutting the loading strips");
  /* The parts of the two boxes outside the disc are not rock. */
  gmshModelOccSynchronize(&ierr);
  int *vols = NULL;
  size_t nv = 0;
  gmshModelGetEntities(&vols, &nv, 3, &ierr);
  for (size_t i = 0; i + 1 < nv; i += 2) {
    double m[3];
    gmshModelOccGetCenterOfMass(3, vols[i + 1], &m[0], &m[1], &m[2], &ierr);
    if (hypot(m[0] - c[0], m[1] - c[1]) > R || fabs(m[2] - c[2]) > t / 2) {
      int dt[2] = {3, vols[i + 1]};
      gmshModelOccRemove(dt, 2, 1, &ierr);
    }
  }
  gmshFree(vols);
  gmshModelOccSynchronize(&ierr);
  if (ierr) return gmsh_failure(err, "removing what lies outside the disc");
  return FDEM_OK;
}

/* Names the disc's boundary surfaces: flat faces, the two strips (curved,
 * beyond the cut planes), and the rest of the rim. */
static fdem_status name_disc_surfaces(const fdem_geometry *g, const int *skip, size_t n_skip, fdem_error *err)
{
  int ierr = 0, *bnd = NULL, vol_tags[MAX_PIECES];
  size_t nb = 0, nvt = 0;
  fdem_status found = volumes_and_boundary(vol_tags, &nvt, &bnd, &nb, err);
  if (found != FDEM_OK) return found;
  int faces[16], nfaces = 0, ymax[8], nymax = 0, ymin[8], nymin = 0, rim[16], nrim = 0, outer[48], nouter = 0;
  double tol = 1e-5 * g->disc_radius, yc = g->disc_radius * cos(g->disc_strip_half_angle);
  for (size_t i = 0; i + 1 < nb; i += 2) {
    int tag = abs(bnd[i + 1]);
    if (in_list(tag, skip, n_skip)) continue;
    double lo[3], hi[3];
    gmshModelGetBoundingBox(2, tag, &lo[0], &lo[1], &lo[2], &hi[0], &hi[1], &hi[2], &ierr);
    if (nouter < 48) outer[nouter++] = tag;
    if (hi[2] - lo[2] <= 10 * tol) {
      if (nfaces < 16) faces[nfaces++] = tag;
    } else if (lo[1] >= g->center[1] + yc - 10 * tol) {
      if (nymax < 8) ymax[nymax++] = tag;
    } else if (hi[1] <= g->center[1] - yc + 10 * tol) {
      if (nymin < 8) ymin[nymin++] = tag;
    } else if (nrim < 16) {
      rim[nrim++] = tag;
    }
  }
  gmshFree(bnd);
  fdem_status st = add_group(2, faces, (size_t)nfaces, "disc_faces", err);
  if (st == FDEM_OK) st = add_group(2, ymax, (size_t)nymax, "disc_strip_ymax", err);
  if (st == FDEM_OK) st = add_group(2, ymin, (size_t)nymin, "disc_strip_ymin", err);
  if (st == FDEM_OK) st = add_group(2, rim, (size_t)nrim, "disc_rim", err);
  if (st == FDEM_OK) st = add_group(2, outer, (size_t)nouter, "outer", err);
  if (st == FDEM_OK) st = add_group(3, vol_tags, nvt, FDEM_GENERATED_VOLUME_NAME, err);
  if (st == FDEM_OK && (nymax == 0 || nymin == 0))
    st = fdem_fail(err, FDEM_ERR_MESH, "the disc's loading strips were not found after the cut");
  return st;
}

static fdem_status build_geometry(const fdem_geometry *g, fdem_error *err)
{
  int ierr = 0;
  gmshModelAdd("fdem", &ierr);
  if (g->type == FDEM_GEOM_DISC) return build_disc(g, err);
  int box = gmshModelOccAddBox(g->center[0] - g->size[0] / 2, g->center[1] - g->size[1] / 2,
                               g->center[2] - g->size[2] / 2, g->size[0], g->size[1], g->size[2], -1, &ierr);
  if (ierr) return gmsh_failure(err, "adding the box");
  if (g->type == FDEM_GEOM_BOX_WITH_CAVITY) {
    int tool;
    if (g->cavity_shape == FDEM_CAVITY_SPHERE) {
      tool = gmshModelOccAddSphere(g->cavity_center[0], g->cavity_center[1], g->cavity_center[2], g->cavity_radius,
                                   -1, -M_PI / 2, M_PI / 2, 2 * M_PI, &ierr);
    } else {
      double L = g->cavity_length;
      const double *a = g->cavity_axis, *c = g->cavity_center;
      tool = gmshModelOccAddCylinder(c[0] - a[0] * L / 2, c[1] - a[1] * L / 2, c[2] - a[2] * L / 2, a[0] * L,
                                     a[1] * L, a[2] * L, g->cavity_radius, -1, 2 * M_PI, &ierr);
    }
    if (ierr) return gmsh_failure(err, "adding the cavity");
    int obj[2] = {3, box}, tl[2] = {3, tool};
    int *out = NULL, **map = NULL;
    size_t nout = 0, *map_n = NULL, map_nn = 0;
    gmshModelOccCut(obj, 2, tl, 2, &out, &nout, &map, &map_n, &map_nn, -1, 1, 1, &ierr);
    for (size_t i = 0; i < map_nn; i++) gmshFree(map[i]);
    gmshFree(map);
    gmshFree(map_n);
    gmshFree(out);
    if (ierr) return gmsh_failure(err, "cutting the cavity out of the box");
  }
  gmshModelOccSynchronize(&ierr);
  if (ierr) return gmsh_failure(err, "synchronizing the geometry");
  return FDEM_OK;
}

/* Embeds each plane of the initial cracks and joints in the rock (fragment:
 * one conforming mesh whose faces lie on it) and names its surfaces
 * "initial_crack_<i>" (the scene's plane i); their tags go to disc_tags for
 * the size field and to keep them out of the boundary's names. An unbounded
 * plane is a disc larger than the model, and the parts of it left outside
 * the rock by the fragment (bounding no volume) are removed; a plane that
 * cuts the rock through splits it into volumes that share its faces. */
static fdem_status embed_initial_cracks(const fdem_scene *s, int *disc_tags, size_t *n_disc, fdem_error *err)
{
  *n_disc = 0;
  if (s->initial_crack_count == 0) return FDEM_OK;
  int ierr = 0, tools[2 * FDEM_MAX_INITIAL_CRACKS];
  const fdem_geometry *g = &s->geometry;
  double diag = sqrt(g->size[0] * g->size[0] + g->size[1] * g->size[1] + g->size[2] * g->size[2]);
  for (int i = 0; i < s->initial_crack_count; i++) {
    const fdem_initial_crack *ic = &s->initial_cracks[i];
    const double *c = ic->center, *n = ic->normal;
    double r = ic->radius;
    if (!isfinite(r)) { /* large enough to cut the whole box from any centre */
      double dc[3] = {c[0] - g->center[0], c[1] - g->center[1], c[2] - g->center[2]};
      r = sqrt(dc[0] * dc[0] + dc[1] * dc[1] + dc[2] * dc[2]) + diag;
    }
    int disk = gmshModelOccAddDisk(c[0], c[1], c[2], r, r, -1, &ierr);
    /* From the xy-plane to the disc's plane: about z x n by acos(n_z). */
    double ax[3] = {-n[1], n[0], 0}, len = hypot(n[0], n[1]);
    int dt[2] = {2, disk};
    if (len > 1e-12) gmshModelOccRotate(dt, 2, c[0], c[1], c[2], ax[0], ax[1], ax[2], atan2(len, n[2]), &ierr);
    if (ierr) return gmsh_failure(err, "adding an initial crack's or a joint's plane");
    tools[2 * i] = 2, tools[2 * i + 1] = disk;
  }
  int *vols = NULL, *out = NULL, **map = NULL;
  size_t nv = 0, nout = 0, *map_n = NULL, map_nn = 0;
  gmshModelOccSynchronize(&ierr);
  gmshModelGetEntities(&vols, &nv, 3, &ierr);
  gmshModelOccFragment(vols, nv, tools, 2 * (size_t)s->initial_crack_count, &out, &nout, &map, &map_n, &map_nn, -1, 1, 1,
                       &ierr);
  fdem_status st = ierr ? gmsh_failure(err, "embedding the initial cracks and joints") : FDEM_OK;
  gmshModelOccSynchronize(&ierr);
  /* map[k] lists what input k became: the volumes first, then the planes.
   * A piece in the rock bounds volumes (a plane that cuts the rock through)
   * or is embedded in one (a disc inside it); the others lie outside the
   * rock or in the cavity. */
  size_t nvol = nv / 2;
  int inner[MAX_PIECES], overflow = 0;
  size_t n_inner = 0;
  {
    int *vl = NULL;
    size_t nvl = 0;
    gmshModelGetEntities(&vl, &nvl, 3, &ierr);
    for (size_t k = 0; k + 1 < nvl; k += 2) {
      int *em = NULL;
      size_t nem = 0;
      gmshModelMeshGetEmbedded(3, vl[k + 1], &em, &nem, &ierr);
      for (size_t q = 0; q + 1 < nem; q += 2)
        if (em[q] == 2 && n_inner < MAX_PIECES) inner[n_inner++] = em[q + 1];
        else if (em[q] == 2) overflow = 1;
      gmshFree(em);
    }
    gmshFree(vl);
  }
  int outside[2 * MAX_PIECES];
  size_t n_outside = 0;
  for (int i = 0; st == FDEM_OK && i < s->initial_crack_count && nvol + i < map_nn; i++) {
    int tags[MAX_PIECES];
    size_t nt = 0;
    for (size_t j = 0; j + 1 < map_n[nvol + i]; j += 2) {
      if (map[nvol + i][j] != 2) continue;
      int tag = map[nvol + i][j + 1], *up = NULL, *down = NULL;
      size_t nup = 0, ndown = 0;
      gmshModelGetAdjacencies(2, tag, &up, &nup, &down, &ndown, &ierr);
      gmshFree(up);
      gmshFree(down);
      if (nup == 0 && !in_list(tag, inner, n_inner)) {
        int seen = 0;
        for (size_t k = 0; k < n_outside; k++) seen |= outside[2 * k + 1] == tag;
        if (!seen && n_outside < MAX_PIECES) outside[2 * n_outside] = 2, outside[2 * n_outside++ + 1] = tag;
        else if (!seen) overflow = 1;
      } else if (!in_list(tag, tags, nt)) {
        if (nt < MAX_PIECES) tags[nt++] = tag;
        else overflow = 1;
      }
    }
    char name[32];
    snprintf(name, sizeof name, "initial_crack_%d", i);
    if (nt == 0) st = fdem_fail(err, FDEM_ERR_MESH, "%s: the plane does not meet the rock", s->initial_cracks[i].where);
    else st = add_group(2, tags, nt, name, err);
    for (size_t j = 0; j < nt; j++) {
      if (*n_disc < MAX_PIECES) disc_tags[(*n_disc)++] = tags[j];
      else overflow = 1;
    }
  }
  if (st == FDEM_OK && overflow)
    st = fdem_fail(err, FDEM_ERR_MESH, "/joints: the planes are cut into more than %d pieces", MAX_PIECES);
  if (st == FDEM_OK && n_outside > 0) {
    gmshModelOccRemove(outside, 2 * n_outside, 1, &ierr);
    if (ierr) st = gmsh_failure(err, "removing the parts of unbounded planes outside the rock");
    gmshModelOccSynchronize(&ierr);
  }
  for (size_t i = 0; i < map_nn; i++) gmshFree(map[i]);
  gmshFree(map);
  gmshFree(map_n);
  gmshFree(out);
  gmshFree(vols);
  gmshModelOccSynchronize(&ierr);
  return st;
}

/* Builds and meshes the scene's geometry in the current Gmsh session, in
 * the canonical frame (mesh_frame.c): the geometry and the planes are moved
 * there, the nodes are moved back by the caller. */
static fdem_status generate_in_session(const fdem_scene *scene, mesh_frame *frame, fdem_error *err)
{
  if (scene->geometry.type == FDEM_GEOM_MSH_FILE)
    return fdem_fail(err, FDEM_ERR_INTERNAL, "a msh_file geometry is read, not generated");
  mesh_frame_for(&scene->geometry, frame);
  fdem_scene *s = malloc(sizeof *s); /* a shallow copy: only what the meshing reads is moved */
  if (!s) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  *s = *scene;
  mesh_frame_geometry(frame, &scene->geometry, &s->geometry);
  for (int i = 0; i < s->initial_crack_count; i++) mesh_frame_plane(frame, &scene->initial_cracks[i], &s->initial_cracks[i]);
  int disc_tags[MAX_PIECES];
  size_t n_disc = 0;
  fdem_status st = build_geometry(&s->geometry, err);
  if (st == FDEM_OK) st = embed_initial_cracks(s, disc_tags, &n_disc, err);
  if (st == FDEM_OK)
    st = s->geometry.type == FDEM_GEOM_DISC ? name_disc_surfaces(&s->geometry, disc_tags, n_disc, err)
                                            : name_surfaces(&s->geometry, frame, disc_tags, n_disc, err);
  if (st == FDEM_OK) st = set_sizes(s, disc_tags, n_disc, err);
  if (st == FDEM_OK) {
    int ierr = 0;
    gmshModelMeshGenerate(3, &ierr);
    if (ierr) st = gmsh_failure(err, "generating the 3D mesh");
  }
  free(s);
  return st;
}

/* The Gmsh model's nodes moved back to the world, for a mesh Gmsh writes. */
static fdem_status nodes_to_world(const mesh_frame *frame, fdem_error *err)
{
  if (mesh_frame_is_identity(frame)) return FDEM_OK;
  size_t *tags = NULL, nt = 0, nc = 0, np = 0;
  double *xyz = NULL, *par = NULL;
  int ierr = 0;
  gmshModelMeshGetNodes(&tags, &nt, &xyz, &nc, &par, &np, -1, -1, 0, 0, &ierr);
  if (!ierr) mesh_frame_to_world(frame, xyz, (int64_t)nt);
  for (size_t i = 0; i < nt && !ierr; i++) gmshModelMeshSetNode(tags[i], &xyz[3 * i], 3, NULL, 0, &ierr);
  gmshFree(tags);
  gmshFree(xyz);
  gmshFree(par);
  return ierr ? gmsh_failure(err, "moving the nodes back from the meshing frame") : FDEM_OK;
}

fdem_status fdem_mesh_generate(const fdem_scene *s, fdem_mesh *out, fdem_error *err)
{
  memset(out, 0, sizeof *out);
  int threads = gmsh_session_begin();
  mesh_frame frame;
  fdem_status st = generate_in_session(s, &frame, err);
  if (st == FDEM_OK) st = gmsh_extract_mesh(out, err);
  gmsh_session_end(threads);
  if (st == FDEM_OK) mesh_frame_to_world(&frame, out->xyz, out->n_nodes);
  if (st != FDEM_OK) fdem_mesh_free(out);
  return st;
}

fdem_status fdem_mesh_export_msh(const fdem_scene *s, const char *path, int binary, fdem_error *err)
{
  int threads = gmsh_session_begin();
  mesh_frame frame;
  fdem_status st = generate_in_session(s, &frame, err);
  if (st == FDEM_OK) st = nodes_to_world(&frame, err);
  if (st == FDEM_OK) {
    int ierr = 0;
    gmshOptionSetNumber("Mesh.MshFileVersion", 4.1, &ierr);
    gmshOptionSetNumber("Mesh.Binary", binary ? 1 : 0, &ierr);
    gmshWrite(path, &ierr);
    if (ierr) st = gmsh_failure(err, "writing the mesh file");
  }
  gmsh_session_end(threads);
  return st;
}
