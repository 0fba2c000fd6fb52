/* The injected fluid (seed eq. 1): a compressible liquid of fixed mass
 * balance filling the cavity and every broken crack element hydraulically
 * connected to it, at one uniform pressure (toughness-dominated regime: no
 * viscous losses, impermeable rock).
 *
 *   P = max(P_floor, P0 + K ln(m / (V rho0))),   dm/dt = rho0 Q(t)
 *
 * or P(t) prescribed. V is the cavity volume from its faces (divergence
 * theorem, current positions) plus, for each wet crack element, the volume
 * between its two faces (integral of the opening over the face, 7 points).
 * A broken element is wet when it shares an edge with the cavity wall or
 * with a wet element (flood fill over the mesh edges, run only when
 * elements break). The pressure pushes on the cavity faces and on both
 * faces of every wet crack element.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

typedef struct {
  int64_t a, b; /* mesh node ids, a < b */
  int64_t owner; /* crack element, or -1 for a cavity face edge */
} edge_key;

static int cmp_edge(const void *x, const void *y)
{
  const edge_key *p = x, *q = y;
  if (p->a != q->a) return p->a < q->a ? -1 : 1;
  if (p->b != q->b) return p->b < q->b ? -1 : 1;
  return (p->owner > q->owner) - (p->owner < q->owner);
}

static edge_key make_edge(int64_t u, int64_t v, int64_t owner)
{
  return u < v ? (edge_key){u, v, owner} : (edge_key){v, u, owner};
}

/* Builds the edge adjacency: crack elements that share a mesh edge, and
 * which crack elements touch the cavity wall. */
static fdem_status build_adjacency(fdem_sim *s, fdem_error *err)
{
  const fdem_model *m = s->model;
  fluid_state *f = &s->fluid;
  int64_t n_cav = 0;
  for (int i = 0; i < f->n_surfaces; i++) n_cav += m->surface_offset[f->surface[i] + 1] - m->surface_offset[f->surface[i]];
  int64_t ne = 3 * (s->n_cracks + n_cav);
  edge_key *e = malloc((size_t)(ne + 1) * sizeof *e);
  f->touches_cavity = calloc((size_t)s->n_cracks + 1, 1);
  f->adj_start = calloc((size_t)s->n_cracks + 1, sizeof(int64_t));
  if (!e || !f->touches_cavity || !f->adj_start) {
    free(e);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (fluid connectivity)");
  }
  int64_t k = 0;
  for (int64_t c = 0; c < s->n_cracks; c++)
    for (int j = 0; j < 3; j++) {
      const int64_t *nd = m->cracks[c].node[0];
      e[k++] = make_edge(m->node_origin[nd[j]], m->node_origin[nd[(j + 1) % 3]], c);
    }
  for (int i = 0; i < f->n_surfaces; i++)
    for (int64_t fc = m->surface_offset[f->surface[i]]; fc < m->surface_offset[f->surface[i] + 1]; fc++)
      for (int j = 0; j < 3; j++)
        e[k++] = make_edge(m->node_origin[m->faces[fc].node[j]], m->node_origin[m->faces[fc].node[(j + 1) % 3]], -1);
  qsort(e, (size_t)k, sizeof *e, cmp_edge);
  /* Runs of equal edges: cavity members mark their cracks; crack pairs are neighbours. */
  int64_t pairs = 0;
  for (int pass = 0; pass < 2; pass++) {
    for (int64_t i = 0; i < k;) {
      int64_t j = i;
      while (j < k && e[j].a == e[i].a && e[j].b == e[i].b) j++;
      int cavity = e[i].owner < 0; /* sorted: -1 owners first */
      for (int64_t p = i; p < j; p++) {
        if (e[p].owner < 0) continue;
        if (cavity && pass == 0) f->touches_cavity[e[p].owner] = 1;
        for (int64_t q = i; q < j; q++)
          if (q != p && e[q].owner >= 0) {
            if (pass == 0) f->adj_start[e[p].owner + 1]++;
            else f->adj[f->fill[e[p].owner]++] = e[q].owner;
          }
      }
      i = j;
    }
    if (pass == 0) {
      for (int64_t c = 0; c < s->n_cracks; c++) f->adj_start[c + 1] += f->adj_start[c];
      pairs = f->adj_start[s->n_cracks];
      f->adj = malloc((size_t)(pairs + 1) * sizeof(int64_t));
      f->fill = malloc((size_t)(s->n_cracks + 1) * sizeof(int64_t));
      f->stack = malloc((size_t)(s->n_cracks + 1) * sizeof(int64_t));
      f->wet = calloc((size_t)s->n_cracks + 1, 1);
      f->wet_list = malloc((size_t)(s->n_cracks + 1) * sizeof(int64_t));
      if (!f->adj || !f->fill || !f->stack || !f->wet || !f->wet_list) {
        free(e);
        return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (fluid connectivity)");
      }
      memcpy(f->fill, f->adj_start, (size_t)s->n_cracks * sizeof(int64_t));
    }
  }
  free(e);
  return FDEM_OK;
}

fdem_status fluid_init(fdem_sim *s, fdem_error *err)
{
  const fdem_fluid *spec = &s->scene->fluid;
  fluid_state *f = &s->fluid;
  if (!spec->present) return FDEM_OK;
  f->active = 1;
  f->surface = malloc((size_t)spec->wetted_count * sizeof(int));
  if (!f->surface) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  for (int i = 0; i < spec->wetted_count; i++) {
    int sid = fdem_model_find_surface(s->model, spec->wetted[i]);
    if (sid < 0)
      return fdem_fail(err, FDEM_ERR_INVALID_SCENE, "/fluid/wetted_surfaces/%d: no surface named \"%s\"", i,
                       spec->wetted[i]);
    f->surface[f->n_surfaces++] = sid;
  }
  fdem_status st = build_adjacency(s, err);
  if (st != FDEM_OK) return st;
  f->volume = fluid_volume(s);
  f->volume0 = f->volume;
  f->pressure = spec->initial_pressure;
  if (spec->injection == FDEM_INJECT_PRESSURE) f->pressure = fdem_time_function_eval(&spec->rate_or_pressure, 0);
  f->mass = spec->reference_density * f->volume * exp((spec->initial_pressure - spec->reference_pressure) / spec->bulk_modulus);
  f->max_pressure = f->pressure;
  f->breakdown_pressure = NAN;
  f->breakdown_time = NAN;
  return FDEM_OK;
}

void fluid_free(fdem_sim *s)
{
  fluid_state *f = &s->fluid;
  free(f->surface);
  free(f->touches_cavity);
  free(f->adj_start);
  free(f->adj);
  free(f->fill);
  free(f->stack);
  free(f->wet);
  free(f->wet_list);
}

/* Flood fill from newly broken elements that touch the cavity or a wet one. */
void fluid_update_connectivity(fdem_sim *s, int64_t first_event)
{
  fluid_state *f = &s->fluid;
  if (!f->active) return;
  int64_t top = 0;
  for (int64_t i = first_event; i < s->n_events; i++) {
    int64_t c = s->events[i].element;
    int reach = f->touches_cavity[c];
    for (int64_t j = f->adj_start[c]; !reach && j < f->adj_start[c + 1]; j++) reach = f->wet[f->adj[j]];
    if (reach && !f->wet[c]) {
      f->wet[c] = 1;
      f->stack[top++] = c;
    }
  }
  while (top > 0) {
    int64_t c = f->stack[--top];
    f->wet_list[f->n_wet++] = c;
    for (int64_t j = f->adj_start[c]; j < f->adj_start[c + 1]; j++) {
      int64_t d = f->adj[j];
      if (!f->wet[d] && s->crack_state[d] == CRACK_BROKEN) {
        f->wet[d] = 1;
        f->stack[top++] = d;
      }
    }
  }
}

/* Volume between the two faces of crack c: opening (side 1 - side 0 along
 * the side-0 area vector) averaged over the vertices (exact for a linear
 * opening), times the area. */
static double crack_gap_volume(const fdem_sim *s, int64_t c)
{
  const fdem_crack_element *ce = &s->model->cracks[c];
  double a[3], v = 0;
  face_area(s->x, s->y, s->z, ce->node[0], a);
  for (int k = 0; k < 3; k++) {
    int64_t p = ce->node[0][k], q = ce->node[1][k];
    v += ((s->x[q] - s->x[p]) * a[0] + (s->y[q] - s->y[p]) * a[1] + (s->z[q] - s->z[p]) * a[2]) / 3;
  }
  return v;
}

double fluid_volume(const fdem_sim *s)
{
  const fluid_state *f = &s->fluid;
  const fdem_model *m = s->model;
  double v = 0;
  for (int i = 0; i < f->n_surfaces; i++)
    for (int64_t fc = m->surface_offset[f->surface[i]]; fc < m->surface_offset[f->surface[i] + 1]; fc++) {
      const int64_t *nd = m->faces[fc].node;
      double a[3], c[3] = {0, 0, 0};
      face_area(s->x, s->y, s->z, nd, a);
      for (int k = 0; k < 3; k++) c[0] += s->x[nd[k]] / 3, c[1] += s->y[nd[k]] / 3, c[2] += s->z[nd[k]] / 3;
      v -= (c[0] * a[0] + c[1] * a[1] + c[2] * a[2]) / 3; /* faces point into the cavity */
    }
  for (int64_t i = 0; i < f->n_wet; i++) v += crack_gap_volume(s, f->wet_list[i]);
  return v;
}

/* Mass, volume and pressure at time t, then the pressure loads (added to the
 * external forces, one thread in a fixed order). */
void fluid_loads(fdem_sim *s, double t)
{
  fluid_state *f = &s->fluid;
  if (!f->active) return;
  const fdem_fluid *spec = &s->scene->fluid;
  const fdem_model *m = s->model;
  f->volume = fluid_volume(s);
  if (spec->injection == FDEM_INJECT_RATE) {
    if (s->step > 0) f->mass += s->dt * spec->reference_density * fdem_time_function_eval(&spec->rate_or_pressure, t - 0.5 * s->dt);
    double P = f->volume > 0 ? spec->reference_pressure + spec->bulk_modulus * log(f->mass / (f->volume * spec->reference_density))
                             : spec->reference_pressure;
    f->pressure = fmax(P, spec->pressure_floor);
  } else {
    f->pressure = fmax(fdem_time_function_eval(&spec->rate_or_pressure, t), spec->pressure_floor);
  }
  double P = f->pressure;
  for (int i = 0; i < f->n_surfaces; i++)
    for (int64_t fc = m->surface_offset[f->surface[i]]; fc < m->surface_offset[f->surface[i] + 1]; fc++) {
      double a[3], force[3];
      face_area(s->x, s->y, s->z, m->faces[fc].node, a);
      for (int d = 0; d < 3; d++) force[d] = -P * a[d];
      add_face_force(s, m->faces[fc].node, force);
    }
  for (int64_t i = 0; i < f->n_wet; i++) {
    const fdem_crack_element *ce = &m->cracks[f->wet_list[i]];
    double a[3], force[3];
    face_area(s->x, s->y, s->z, ce->node[0], a); /* points from side 0 into side 1 */
    for (int d = 0; d < 3; d++) force[d] = -P * a[d];
    add_face_force(s, ce->node[0], force);
    for (int d = 0; d < 3; d++) force[d] = P * a[d];
    add_face_force(s, ce->node[1], force);
  }
  /* Breakdown: the pressure peak that comes with the first Mode I crack. */
  if (P > f->max_pressure) {
    f->max_pressure = P;
    f->max_pressure_time = t;
  }
  if (isnan(f->breakdown_pressure) && s->n_broken[FDEM_MODE_I] > 0) {
    f->breakdown_pressure = f->max_pressure;
    f->breakdown_time = f->max_pressure_time;
  }
}
