/* Boundary conditions and loads.
 *
 * Constraints (fixed components, prescribed velocities) act on the distinct
 * nodes of a named surface and are imposed on the half-step velocity after
 * the free update, the reaction being the force that made the difference.
 * Loads are nodal forces: gravity (m g), tractions on reference areas (dead
 * loads), pressures on current areas (follower loads), and the in-situ
 * stress's tractions on the outer boundary (sigma0 n, reference areas),
 * which balance the initial element stress exactly.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

static int cmp_i64(const void *a, const void *b)
{
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

static fdem_status surface_nodes(const fdem_model *m, int sid, node_set *out, fdem_error *err)
{
  int64_t f0 = m->surface_offset[sid], f1 = m->surface_offset[sid + 1];
  out->node = malloc((size_t)(3 * (f1 - f0) + 1) * sizeof *out->node);
  if (!out->node) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  int64_t n = 0;
  for (int64_t f = f0; f < f1; f++)
    for (int k = 0; k < 3; k++) out->node[n++] = m->faces[f].node[k];
  qsort(out->node, (size_t)n, sizeof *out->node, cmp_i64);
  int64_t u = 0;
  for (int64_t i = 0; i < n; i++)
    if (u == 0 || out->node[i] != out->node[u - 1]) out->node[u++] = out->node[i];
  out->count = u;
  return FDEM_OK;
}

/* Every node of the tets of volume vid: a body held or moved whole. */
static fdem_status volume_nodes(const fdem_model *m, int vid, node_set *out, fdem_error *err)
{
  uint8_t *in = calloc((size_t)m->n_nodes + 1, 1);
  out->node = malloc((size_t)(m->n_nodes + 1) * sizeof *out->node);
  if (!in || !out->node) {
    free(in);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  }
  for (int64_t t = 0; t < m->n_tets; t++)
    if (m->tet_volume[t] == vid)
      for (int k = 0; k < 4; k++) in[m->tet[4 * t + k]] = 1;
  out->count = 0;
  for (int64_t n = 0; n < m->n_nodes; n++)
    if (in[n]) out->node[out->count++] = n;
  free(in);
  return FDEM_OK;
}

static int find_volume(const fdem_model *m, const char *name)
{
  for (int i = 0; i < m->n_volumes; i++)
    if (!strcmp(m->volume_names[i], name)) return i;
  return -1;
}

static int face_in_surface_named(const fdem_model *m, const char *name, const fdem_face *f)
{
  int sid = fdem_model_find_surface(m, name);
  if (sid < 0) return 0;
  for (int64_t i = m->surface_offset[sid]; i < m->surface_offset[sid + 1]; i++)
    if (m->faces[i].tet == f->tet && m->faces[i].local == f->local) return 1;
  return 0;
}

/* In-situ tractions act on the outer boundary: every boundary face except the
 * cavity (the generated "cavity" surface and the fluid's wetted surfaces),
 * which is an excavation and starts traction-free. */
static fdem_status select_traction_faces(fdem_sim *s, fdem_error *err)
{
  const fdem_model *m = s->model;
  if (!s->scene->has_in_situ_stress) return FDEM_OK;
  s->traction_faces = malloc((size_t)(m->n_boundary_faces + 1) * sizeof *s->traction_faces);
  if (!s->traction_faces) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  for (int64_t i = 0; i < m->n_boundary_faces; i++) {
    const fdem_face *f = &m->boundary[i];
    int inner = face_in_surface_named(m, "cavity", f);
    for (int w = 0; !inner && s->scene->fluid.present && w < s->scene->fluid.wetted_count; w++)
      inner = face_in_surface_named(m, s->scene->fluid.wetted[w], f);
    if (!inner) s->traction_faces[s->n_traction_faces++] = *f;
  }
  return FDEM_OK;
}

fdem_status boundary_init(fdem_sim *s, fdem_error *err)
{
  const fdem_scene *sc = s->scene;
  s->n_bcs = sc->bc_count;
  s->bcs = calloc((size_t)sc->bc_count + 1, sizeof *s->bcs);
  s->reactions = calloc((size_t)sc->bc_count + 1, sizeof *s->reactions);
  s->reaction_bc = calloc((size_t)sc->bc_count + 1, sizeof *s->reaction_bc);
  if (!s->bcs || !s->reactions || !s->reaction_bc) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  for (int i = 0; i < sc->bc_count; i++) {
    bc_runtime *b = &s->bcs[i];
    b->bc = &sc->bcs[i];
    fdem_status st;
    if (b->bc->volume[0]) {
      b->surface = -1;
      int vid = find_volume(s->model, b->bc->volume);
      if (vid < 0)
        return fdem_fail(err, FDEM_ERR_INVALID_SCENE, "/boundary_conditions/%d/volume: no volume named \"%s\"", i,
                         b->bc->volume);
      st = volume_nodes(s->model, vid, &b->nodes, err);
    } else {
      b->surface = fdem_model_find_surface(s->model, b->bc->surface);
      if (b->surface < 0)
        return fdem_fail(err, FDEM_ERR_INVALID_SCENE, "/boundary_conditions/%d/surface: no surface named \"%s\"", i,
                         b->bc->surface);
      st = surface_nodes(s->model, b->surface, &b->nodes, err);
      const fdem_model *m = s->model;
      for (int64_t f = m->surface_offset[b->surface]; st == FDEM_OK && f < m->surface_offset[b->surface + 1]; f++)
        if (m->faces[f].interior && (b->bc->type == FDEM_BC_PRESSURE || b->bc->type == FDEM_BC_TRACTION))
          /* which side would it push? A load acts on the rock's boundary; a fluid in a crack is the fluid's */
          st = fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                         "/boundary_conditions/%d/surface: surface \"%s\" lies inside the mesh (a face between "
                         "two tetrahedra); a %s acts on the boundary (a pressurized crack is the fluid's: "
                         "fluid/wetted_surfaces)", i, b->bc->surface,
                         b->bc->type == FDEM_BC_PRESSURE ? "pressure" : "traction");
    }
    if (st != FDEM_OK) return st;
    if (b->bc->type == FDEM_BC_FIXED || b->bc->type == FDEM_BC_VELOCITY) {
      for (int64_t k = 0; k < b->nodes.count; k++)
        for (int c = 0; c < 3; c++)
          if (b->bc->type == FDEM_BC_FIXED ? b->bc->fixed[c] : b->bc->component == c)
            s->constrained[b->nodes.node[k]] |= (uint8_t)(1u << c);
      fdem_reaction *r = &s->reactions[s->n_reactions];
      snprintf(r->surface, sizeof r->surface, "%s", b->bc->volume[0] ? b->bc->volume : b->bc->surface);
      /* Two conditions on one name (x held and z moved on one face, or a
       * volume and a surface of one name) get columns of their own: the
       * later one is suffixed with its condition's index. */
      char base[FDEM_NAME_MAX];
      memcpy(base, r->surface, sizeof base);
      for (int q = 0, attempt = 0; q < s->n_reactions; q++)
        if (!strcmp(s->reactions[q].surface, r->surface)) {
          /* The suffixed name may clash too (a surface named "a_bc2"): then
           * "_bcI.2", "_bcI.3", ... from the base, checked again; finite, as
           * there are fewer reactions than attempts' names. */
          char suffix[32];
          int n = attempt++ ? snprintf(suffix, sizeof suffix, "_bc%d.%d", i, attempt)
                            : snprintf(suffix, sizeof suffix, "_bc%d", i);
          size_t keep = strlen(base);
          if (keep + (size_t)n >= sizeof r->surface) keep = sizeof r->surface - 1 - (size_t)n;
          memcpy(r->surface, base, keep);
          memcpy(r->surface + keep, suffix, (size_t)n + 1);
          q = -1;
        }
      s->reaction_bc[s->n_reactions++] = i;
    }
  }
  s->is_loaded = calloc((size_t)s->n_nodes + 1, 1);
  s->loaded = malloc((size_t)(s->n_nodes + 1) * sizeof *s->loaded);
  if (!s->is_loaded || !s->loaded) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  const double *g = sc->gravity;
  int gravity = g[0] != 0 || g[1] != 0 || g[2] != 0;
  s->constrained_nodes = malloc((size_t)(s->n_nodes + 1) * sizeof *s->constrained_nodes);
  if (!s->constrained_nodes) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  for (int64_t n = 0; n < s->n_nodes; n++) {
    if (gravity || s->constrained[n]) boundary_mark_loaded(s, n); /* reactions are external forces */
    if (s->constrained[n]) s->constrained_nodes[s->n_constrained_nodes++] = n;
  }
  return select_traction_faces(s, err);
}

void boundary_free(fdem_sim *s)
{
  for (int i = 0; s->bcs && i < s->n_bcs; i++) free(s->bcs[i].nodes.node);
  free(s->bcs);
  free(s->reactions);
  free(s->reaction_bc);
  free(s->traction_faces);
  free(s->is_loaded);
  free(s->loaded);
  free(s->constrained_nodes);
}

/* Area vector (outward, magnitude = area) of face f from coordinate arrays. */
void face_area(const double *x, const double *y, const double *z, const int64_t nd[3], double a[3])
{
  double u[3] = {x[nd[1]] - x[nd[0]], y[nd[1]] - y[nd[0]], z[nd[1]] - z[nd[0]]};
  double v[3] = {x[nd[2]] - x[nd[0]], y[nd[2]] - y[nd[0]], z[nd[2]] - z[nd[0]]};
  a[0] = 0.5 * (u[1] * v[2] - u[2] * v[1]);
  a[1] = 0.5 * (u[2] * v[0] - u[0] * v[2]);
  a[2] = 0.5 * (u[0] * v[1] - u[1] * v[0]);
}

void boundary_mark_loaded(fdem_sim *s, int64_t n)
{
  if (s->is_loaded[n]) return;
  s->is_loaded[n] = 1;
  s->loaded[s->n_loaded++] = n;
  groups_mark_slow(s, n);
}

void add_face_force(fdem_sim *s, const int64_t nd[3], const double f[3])
{
  for (int k = 0; k < 3; k++) boundary_mark_loaded(s, nd[k]);
  for (int k = 0; k < 3; k++) {
    s->ext_x[nd[k]] += f[0] / 3;
    s->ext_y[nd[k]] += f[1] / 3;
    s->ext_z[nd[k]] += f[2] / 3;
  }
}

void boundary_loads(fdem_sim *s, double t)
{
  const fdem_model *m = s->model;
  const double *g = s->scene->gravity;
  /* Only loaded nodes can hold a force (every node, with gravity). */
  for (int64_t i = 0; i < s->n_loaded; i++) {
    int64_t n = s->loaded[i];
    s->ext_x[n] = s->mass[n] * g[0];
    s->ext_y[n] = s->mass[n] * g[1];
    s->ext_z[n] = s->mass[n] * g[2];
  }
  /* Face loads touch shared nodes: one thread, in a fixed order. */
  for (int i = 0; i < s->n_bcs; i++) {
    const fdem_bc *bc = s->bcs[i].bc;
    if (bc->type != FDEM_BC_PRESSURE && bc->type != FDEM_BC_TRACTION) continue;
    double p = fdem_time_function_eval(&bc->value[0], t), tr[3];
    for (int c = 0; bc->type == FDEM_BC_TRACTION && c < 3; c++) tr[c] = fdem_time_function_eval(&bc->value[c], t);
    int sid = s->bcs[i].surface;
    for (int64_t f = m->surface_offset[sid]; f < m->surface_offset[sid + 1]; f++) {
      double a[3], force[3];
      if (bc->type == FDEM_BC_PRESSURE) {
        face_area(s->x, s->y, s->z, m->faces[f].node, a);
        for (int c = 0; c < 3; c++) force[c] = -p * a[c];
      } else {
        face_area(m->x0, m->y0, m->z0, m->faces[f].node, a);
        double area = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        for (int c = 0; c < 3; c++) force[c] = tr[c] * area;
      }
      add_face_force(s, m->faces[f].node, force);
    }
  }
  if (s->n_traction_faces) {
    const double *p = s->tc.prestress;
    double S[9] = {p[0], p[5], p[4], p[5], p[1], p[3], p[4], p[3], p[2]};
    for (int64_t i = 0; i < s->n_traction_faces; i++) {
      double a[3], force[3];
      face_area(m->x0, m->y0, m->z0, s->traction_faces[i].node, a);
      for (int r = 0; r < 3; r++) force[r] = S[3 * r] * a[0] + S[3 * r + 1] * a[1] + S[3 * r + 2] * a[2];
      add_face_force(s, s->traction_faces[i].node, force);
    }
  }
}
