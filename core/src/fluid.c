/* The injected fluid (seed eq. 1): a compressible liquid of fixed mass
 * balance filling the cavity and every broken crack element hydraulically
 * connected to it, at one uniform pressure (toughness-dominated regime: no
 * viscous losses, impermeable rock).
 *
 *   P = max(P_floor, P0 + K ln(m / (V rho0))),   dm/dt = rho0 Q(t)
 *
 * or P(t) prescribed. V is the volume enclosed by the cavity faces and both
 * faces of every wet crack element, closed across the gaps between node
 * copies (fluid_surface.c). A broken element is wet when it shares an edge with the cavity wall or
 * with a wet element (flood fill over the mesh edges, run only when
 * elements break). The pressure pushes on the nodes with P dV/dx.
 *
 * Energy: a liquid of mass m filling V_l at pressure P stores
 *   E = V_l (P0 (e^x - 1) + K (e^x - 1 - x)),  x = (P - P0) / K = ln(rho / rho0)
 * (dE/dV = -P at fixed m); below the floor it fills V_l = m / rho(P_floor)
 * and the rest is vapour at P_floor: E - P_floor (V - V_l). Injected mass
 * brings its enthalpy h = (P0 - K (e^-x - 1)) / rho0 = dE/dm. The balance
 * books E - E(0) and the injected work, and the pressure's work on the
 * rock is the fluid's own integral of P dV, so neither is external.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

static double fluid_energy(const fdem_fluid *sp, double m, double V, double P, int floored);
static double fluid_omega2(const fdem_sim *s);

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
  int64_t ne = 3 * (s->n_cracks + f->n_cavity_faces + m->n_boundary_faces);
  edge_key *e = malloc((size_t)(ne + 1) * sizeof *e);
  uint8_t *wetted_face = calloc((size_t)s->n_tets + 1, 1); /* per tet: bit k, its face k bounds the cavity */
  f->touches_cavity = calloc((size_t)s->n_cracks + 1, 1);
  f->touches_outside = calloc((size_t)s->n_cracks + 1, 1);
  f->adj_start = calloc((size_t)s->n_cracks + 1, sizeof(int64_t));
  if (!e || !wetted_face || !f->touches_cavity || !f->touches_outside || !f->adj_start) {
    free(e);
    free(wetted_face);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (fluid connectivity)");
  }
  int64_t k = 0;
  for (int64_t c = 0; c < s->n_cracks; c++)
    for (int j = 0; j < 3; j++) {
      const int64_t *nd = m->cracks[c].node[0];
      e[k++] = make_edge(m->node_origin[nd[j]], m->node_origin[nd[(j + 1) % 3]], c);
    }
  for (int64_t i = 0; i < f->n_cavity_faces; i++)
    for (int j = 0; j < 3; j++) {
      const int64_t *nd = m->faces[f->cavity_face[i]].node;
      e[k++] = make_edge(m->node_origin[nd[j]], m->node_origin[nd[(j + 1) % 3]], -1);
    }
  /* The outer boundary: faces with one tet that do not bound the cavity
   * (owner -2). A wet crack element with an edge there opens to the outside. */
  for (int64_t i = 0; i < f->n_cavity_faces; i++)
    wetted_face[m->faces[f->cavity_face[i]].tet] |= (uint8_t)(1u << m->faces[f->cavity_face[i]].local);
  for (int64_t fc = 0; fc < m->n_boundary_faces; fc++) {
    const fdem_face *b = &m->boundary[fc];
    if (wetted_face[b->tet] & (1u << b->local)) continue;
    for (int j = 0; j < 3; j++)
      e[k++] = make_edge(m->node_origin[b->node[j]], m->node_origin[b->node[(j + 1) % 3]], -2);
  }
  free(wetted_face);
  qsort(e, (size_t)k, sizeof *e, cmp_edge);
  /* Runs of equal edges: cavity members mark their cracks; crack pairs are neighbours. */
  int64_t pairs = 0;
  for (int pass = 0; pass < 2; pass++) {
    for (int64_t i = 0; i < k;) {
      int64_t j = i;
      while (j < k && e[j].a == e[i].a && e[j].b == e[i].b) j++;
      int cavity = 0, outside = 0; /* sorted: -2, then -1 owners first */
      for (int64_t p = i; p < j && e[p].owner < 0; p++) cavity |= e[p].owner == -1, outside |= e[p].owner == -2;
      for (int64_t p = i; p < j; p++) {
        if (e[p].owner < 0) continue;
        if (cavity && pass == 0) f->touches_cavity[e[p].owner] = 1;
        if (outside && pass == 0) f->touches_outside[e[p].owner] = 1;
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

/* The cavity's faces: the wetted surfaces' union (a face in two of them,
 * "cavity" and its part "cavity_wall", is one face), in the surfaces' order.
 * They must close the cavity: a mesh edge on one face only leaves the volume
 * that the divergence theorem sums open, and wrong with no sign of it. */
static fdem_status cavity_faces(fdem_sim *s, fdem_error *err)
{
  const fdem_model *m = s->model;
  fluid_state *f = &s->fluid;
  int64_t n = 0;
  for (int i = 0; i < f->n_surfaces; i++) n += m->surface_offset[f->surface[i] + 1] - m->surface_offset[f->surface[i]];
  f->cavity_face = malloc((size_t)(n + 1) * sizeof *f->cavity_face);
  uint8_t *listed = calloc((size_t)s->n_tets + 1, 1); /* per tet: bit k, its face k is listed */
  edge_key *e = malloc((size_t)(3 * n + 1) * sizeof *e);
  if (!f->cavity_face || !listed || !e) {
    free(listed);
    free(e);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (the cavity's faces)");
  }
  f->n_cavity_faces = 0;
  int64_t k = 0;
  for (int i = 0; i < f->n_surfaces; i++)
    for (int64_t fc = m->surface_offset[f->surface[i]]; fc < m->surface_offset[f->surface[i] + 1]; fc++) {
      const fdem_face *face = &m->faces[fc];
      if (face->interior) { /* which side holds the fluid? A cavity is bounded by the rock's boundary */
        free(listed);
        free(e);
        return fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                         "/fluid/wetted_surfaces/%d: surface \"%s\" lies inside the mesh (a face between two "
                         "tetrahedra); the wetted surfaces bound the cavity, where the mesh has no tets", i,
                         s->scene->fluid.wetted[i]);
      }
      if (listed[face->tet] & (1u << face->local)) continue;
      listed[face->tet] |= (uint8_t)(1u << face->local);
      f->cavity_face[f->n_cavity_faces++] = fc;
      for (int j = 0; j < 3; j++) e[k++] = make_edge(m->node_origin[face->node[j]], m->node_origin[face->node[(j + 1) % 3]], fc);
    }
  /* A pressure or traction on a face the fluid presses on would load it twice. */
  fdem_status st = FDEM_OK;
  for (int i = 0; i < s->n_bcs && st == FDEM_OK; i++) {
    const bc_runtime *b = &s->bcs[i];
    if (b->surface < 0 || (b->bc->type != FDEM_BC_PRESSURE && b->bc->type != FDEM_BC_TRACTION)) continue;
    for (int64_t fc = m->surface_offset[b->surface]; fc < m->surface_offset[b->surface + 1]; fc++)
      if (listed[m->faces[fc].tet] & (1u << m->faces[fc].local)) {
        st = fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                       "/boundary_conditions/%d/surface: the fluid presses on \"%s\" already (fluid/wetted_surfaces): "
                       "a %s there would load it twice", i, b->bc->surface,
                       b->bc->type == FDEM_BC_PRESSURE ? "pressure" : "traction");
        break;
      }
  }
  free(listed);
  if (st != FDEM_OK) {
    free(e);
    return st;
  }
  qsort(e, (size_t)k, sizeof *e, cmp_edge);
  int64_t open = 0, first = -1;
  for (int64_t i = 0; i < k;) {
    int64_t j = i;
    while (j < k && e[j].a == e[i].a && e[j].b == e[i].b) j++;
    if (j - i == 1 && open++ == 0) first = i;
    i = j;
  }
  if (open) {
    int64_t a = e[first].a, b = e[first].b, na = -1, nb = -1; /* mesh nodes: a model copy of each */
    for (int64_t nd = 0; nd < s->n_nodes && (na < 0 || nb < 0); nd++)
      na = na < 0 && m->node_origin[nd] == a ? nd : na, nb = nb < 0 && m->node_origin[nd] == b ? nd : nb;
    st = fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                   "/fluid/wetted_surfaces: the wetted surfaces do not close the cavity: %lld edges lie on one of "
                   "their faces only, the first from (%.4g, %.4g, %.4g) to (%.4g, %.4g, %.4g) m; list every surface "
                   "that bounds the cavity (its wall and its ends)", (long long)open, m->x0[na], m->y0[na],
                   m->z0[na], m->x0[nb], m->y0[nb], m->z0[nb]);
  }
  free(e);
  return st;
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
  fdem_status st = cavity_faces(s, err);
  if (st == FDEM_OK) st = build_adjacency(s, err);
  if (st == FDEM_OK) st = fluid_surface_init(s, err);
  if (st != FDEM_OK) return st;
  /* Wet initial cracks are filled from the start, in index order. */
  for (int64_t c = 0; c < s->n_cracks; c++) {
    int ic = s->model->cracks[c].initial;
    if (ic < 0 || !s->scene->initial_cracks[ic].wet) continue;
    f->wet[c] = 1;
    f->wet_list[f->n_wet++] = c;
    fluid_surface_add_nodes(s, s->model->cracks[c].node[0]);
    fluid_surface_add_nodes(s, s->model->cracks[c].node[1]);
  }
  f->volume = fluid_surface_volume(s);
  if (!(f->volume > 0) && f->n_surfaces > 0)
    return fdem_fail(err, FDEM_ERR_TOPOLOGY,
                     "/fluid/wetted_surfaces: the wetted surfaces enclose %.3g m^3: they must bound the cavity with "
                     "their faces pointing into it", f->volume);
  f->volume0 = f->volume;
  f->pressure = spec->initial_pressure;
  if (spec->injection == FDEM_INJECT_PRESSURE) f->pressure = fdem_time_function_eval(&spec->rate_or_pressure, 0);
  f->mass = spec->reference_density * f->volume * exp((spec->initial_pressure - spec->reference_pressure) / spec->bulk_modulus);
  f->max_pressure = f->pressure;
  f->first_crack_pressure = NAN;
  f->first_crack_time = NAN;
  f->outside_time = NAN;
  for (int64_t i = 0; i < f->n_wet; i++) /* wet initial cracks */
    if (f->touches_outside[f->wet_list[i]] && f->n_wet_outside++ == 0) f->outside_time = 0;
  if (spec->injection == FDEM_INJECT_RATE) {
    f->energy0 = fluid_energy(spec, f->mass, f->volume, f->pressure, 0);
    f->omega2 = fluid_omega2(s);
  }
  return FDEM_OK;
}

void fluid_free(fdem_sim *s)
{
  fluid_state *f = &s->fluid;
  free(f->surface);
  free(f->touches_cavity);
  free(f->touches_outside);
  free(f->adj_start);
  free(f->adj);
  free(f->fill);
  free(f->stack);
  free(f->wet);
  free(f->wet_list);
  fluid_surface_free(f);
}

static double eos_pressure(const fdem_fluid *sp, double m, double V, int *floored)
{
  double P = sp->reference_pressure + sp->bulk_modulus * log(m / (V * sp->reference_density));
  *floored = !(P >= sp->pressure_floor);
  return *floored ? sp->pressure_floor : P;
}

/* Flood fill from newly broken elements that touch the cavity or a wet one.
 * The fluid then fills their open gaps at once: its volume jumps at fixed
 * mass and positions, it does no work on the rock, and the energy it loses
 * (the flow into the gap, not resolved) is booked as flooding. The step's
 * motion happened before, under the pressure of the old wet set, which the
 * work integrals take (fluid_loads). */
void fluid_update_connectivity(fdem_sim *s, int64_t first_event)
{
  fluid_state *f = &s->fluid;
  if (!f->active) return;
  int64_t top = 0, n_wet0 = f->n_wet;
  double V0 = 0;
  for (int64_t i = first_event; i < s->n_events; i++) {
    int64_t c = s->events[i].element;
    int reach = f->touches_cavity[c];
    for (int64_t j = f->adj_start[c]; !reach && j < f->adj_start[c + 1]; j++) reach = f->wet[f->adj[j]];
    if (reach && !f->wet[c]) {
      f->wet[c] = 1;
      f->stack[top++] = c;
    }
  }
  if (top > 0) V0 = fluid_surface_volume(s);
  while (top > 0) {
    int64_t c = f->stack[--top];
    f->wet_list[f->n_wet++] = c;
    if (f->touches_outside[c]) {
      if (f->n_wet_outside++ == 0) f->outside_time = s->time;
    }
    fluid_surface_add_nodes(s, s->model->cracks[c].node[0]);
    fluid_surface_add_nodes(s, s->model->cracks[c].node[1]);
    for (int64_t j = f->adj_start[c]; j < f->adj_start[c + 1]; j++) {
      int64_t d = f->adj[j];
      if (!f->wet[d] && s->crack_state[d] == CRACK_BROKEN) {
        f->wet[d] = 1;
        f->stack[top++] = d;
      }
    }
  }
  if (f->n_wet == n_wet0) return;
  double V1 = fluid_surface_volume(s);
  f->step_flood_volume += V1 - V0;
  const fdem_fluid *sp = &s->scene->fluid;
  if (sp->injection != FDEM_INJECT_RATE || !(V0 > 0) || !(V1 > 0)) return; /* fluid_loads reports V <= 0 */
  int fl0, fl1;
  double P0 = eos_pressure(sp, f->mass, V0, &fl0), P1 = eos_pressure(sp, f->mass, V1, &fl1);
  f->flooding += fluid_energy(sp, f->mass, V0, P0, fl0) - fluid_energy(sp, f->mass, V1, P1, fl1);
  f->step_flooded = 1;
  f->step_pressure_before_flood = P0;
}

/* The stored energy of the fluid (see the top of this file). */
static double fluid_energy(const fdem_fluid *sp, double m, double V, double P, int floored)
{
  double K = sp->bulk_modulus, P0 = sp->reference_pressure, x = (P - P0) / K, em1 = expm1(x);
  double Vl = floored ? m / (sp->reference_density * exp(x)) : V;
  return Vl * (P0 * em1 + K * (em1 - x)) - P * (V - Vl);
}

/* Energy per kilogram that injected liquid brings at pressure P. */
static double injection_enthalpy(const fdem_fluid *sp, double P)
{
  double K = sp->bulk_modulus, P0 = sp->reference_pressure;
  return (P0 - K * expm1(-(P - P0) / K)) / sp->reference_density;
}

/* The fluid's stiffness is K / V g g^T (g = dV/dx): its frequency is at most
 * sqrt(K / V sum |g_n|^2 / m_n), over the nodes that can move. */
static double fluid_omega2(const fdem_sim *s)
{
  const fluid_state *f = &s->fluid;
  if (f->floored) return 0; /* vapour: no stiffness */
  double sum = 0;
  for (int64_t i = 0; i < f->n_slots; i++) {
    int64_t n = f->slot_node[i];
    if (s->constrained[n] == 7) continue;
    const double *g = &f->slot_grad[3 * i];
    sum += (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) / s->mass[n]; /* m <= m + dt d: safe */
  }
  return s->scene->fluid.bulk_modulus / f->volume * sum;
}

/* Mass, volume and pressure at time t, then the pressure loads P dV/dx
 * (added to the external forces, one thread in a fixed order). */
fdem_status fluid_loads(fdem_sim *s, double t, fdem_error *err)
{
  fluid_state *f = &s->fluid;
  if (!f->active) return FDEM_OK;
  const fdem_fluid *spec = &s->scene->fluid;
  double V = fluid_surface_volume(s), P_old = f->pressure, V_old = f->volume;
  /* Closed wet initial cracks alone (no cavity, a prescribed pressure) may
   * hold nothing yet; a cavity always holds some fluid. */
  if (!(V > 0) && (f->n_surfaces > 0 || spec->injection == FDEM_INJECT_RATE))
    return fdem_fail(err, FDEM_ERR_NUMERICAL,
                     "the wetted volume is %.3g m^3 at step %lld, t = %.6g s: the cavity wall has collapsed or "
                     "turned inside out (crushed rock, or a time step too large for the loading)",
                     V, (long long)s->step, t);
  f->volume = V;
  f->step_pressure_work = 0;
  double flood = f->step_flood_volume;
  f->step_flood_volume = 0;
  if (spec->injection == FDEM_INJECT_RATE) {
    double dm = s->step > 0 ? s->dt_prev * spec->reference_density * fdem_time_function_eval(&spec->rate_or_pressure, t - 0.5 * s->dt_prev) : 0;
    double h_old = injection_enthalpy(spec, P_old);
    f->mass += dm;
    f->pressure = eos_pressure(spec, f->mass, V, &f->floored);
    if (s->step > 0) {
      f->injected_work += dm * 0.5 * (h_old + injection_enthalpy(spec, f->pressure));
      /* The rock's motion changed V by V - V_old less what flooding added,
       * under the pressure before the flood. */
      double P_end = f->step_flooded ? f->step_pressure_before_flood : f->pressure;
      double work = 0.5 * (P_old + P_end) * (V - V_old - flood);
      f->pressure_work += work;
      /* The node pass's trapezoid ends this step at the force after the
       * flood (P g of the new wet set), and so does the kinetic energy's
       * product form: that share, 0.5 (P g_new - P_end g_old) . dx, stays
       * in the external work, where the balance finds it in both. */
      f->step_pressure_work = work;
    }
    f->step_flooded = 0;
    f->stored = fluid_energy(spec, f->mass, V, f->pressure, f->floored) - f->energy0;
    f->omega2 = fluid_omega2(s);
  } else {
    f->pressure = fmax(fdem_time_function_eval(&spec->rate_or_pressure, t), spec->pressure_floor);
  }
  double P = f->pressure;
  for (int64_t i = 0; i < f->n_slots; i++) {
    int64_t n = f->slot_node[i];
    const double *g = &f->slot_grad[3 * i];
    s->ext_x[n] += P * g[0], s->ext_y[n] += P * g[1], s->ext_z[n] += P * g[2];
  }
  if (P > f->max_pressure) {
    f->max_pressure = P;
    f->max_pressure_time = t;
  }
  if (isnan(f->first_crack_pressure) && s->n_events > 0) {
    f->first_crack_pressure = P;
    f->first_crack_time = t;
  }
  return FDEM_OK;
}
