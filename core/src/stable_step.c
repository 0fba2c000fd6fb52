/* The stable time step: the smallest of the limits of every stiffness in the
 * model, times the scene's safety factor; the governing limit is recorded.
 *
 * Element: 2 / omega with omega a bound on the tet's largest frequency
 * under its lumped masses (solid.c tet_stable_step). The viscous term needs no limit of its own: it is
 * integrated semi-implicitly (solid.c, docs/formulation.md), and
 * mass-proportional damping exactly. Crack elements: those that exist (with
 * adaptive insertion the step starts at the tets' limit and falls as
 * elements are inserted, stable_step_follow). The fluid:
 * fluid.c (fluid_omega2). Contact caps its penalties instead (contact.c).
 */
#include <math.h>
#include <stdlib.h>

#include "sim_internal.h"

/* The crack elements' limit at node n: the stiffness a node feels from its
 * crack elements is bounded by the sum over them of 2 k A / 3 (Gershgorin
 * over the pair: the consistent point integral has row sum A/3; the tangent
 * of the law never exceeds k); with the node's mass that is a frequency
 * bound, and dt = 2 / omega. */
static double crack_node_step(const fdem_sim *s, int64_t n)
{
  return s->crack_node_stiff[n] > 0 ? 2 * sqrt(s->mass[n] / s->crack_node_stiff[n]) : INFINITY;
}

/* Element c's penalty on its six nodes (it exists from now on). */
static void add_crack_stiffness(fdem_sim *s, int64_t c)
{
  double k = 2 * s->crack_stiffness[c] * s->crack_area0[c] / 3;
  for (int side = 0; side < 2; side++)
    for (int j = 0; j < 3; j++) s->crack_node_stiff[s->model->cracks[c].node[side][j]] += k;
}

/* The step from the limits known: tets, existing crack elements, fluid. */
static void combine_limits(fdem_sim *s)
{
  double best = s->dt_tet, crack = s->dt_crack;
  s->dt_limit = FDEM_DT_ELEMENT;
  s->dt_limit_element = s->dt_tet_element;
  /* Crack penalties stiffen the same nodes: frequencies add in squares. */
  if (crack < best) {
    s->dt_limit = FDEM_DT_CRACK;
    s->dt_limit_element = -1;
  }
  if (isfinite(crack)) best = 1.0 / sqrt(1.0 / (best * best) + 1.0 / (crack * crack));
  s->omega2_mech = 4 / (best * best);
  /* The fluid's stiffness K / V g g^T (fluid.c) adds its frequency in
   * squares too, counted twice over here: room for it to grow fourfold as
   * wet cracks join before the step's own check stops the run. Its value at
   * creation, when the step falls later too: that room is the fluid's own
   * (raise_viscous_inertia and the step's check in sim.c follow it). */
  double fluid = s->fluid_omega2_0 > 0 ? 1 / sqrt(s->fluid_omega2_0) : INFINITY;
  if (fluid < best && fluid < crack) {
    s->dt_limit = FDEM_DT_FLUID;
    s->dt_limit_element = -1;
  }
  if (isfinite(fluid)) best = 1.0 / sqrt(1.0 / (best * best) + 1.0 / (fluid * fluid));
  s->dt_stable = best;
}

void stable_step_compute(fdem_sim *s)
{
  double best = INFINITY;
  int64_t arg = -1;
  for (int64_t t = 0; t < s->n_tets; t++) {
    double dt = s->tc.dt_element[t];
    if (dt < best) {
      best = dt;
      arg = t;
    }
  }
  s->dt_tet = best;
  s->dt_tet_element = arg;
  s->fluid_omega2_0 = s->fluid.omega2;
  /* The crack elements that exist: all of them, or with adaptive insertion
   * the live ones (planes at creation); those inserted later join through
   * stable_step_follow. */
  for (int64_t n = 0; n < s->n_nodes; n++) s->crack_node_stiff[n] = 0;
  for (int64_t c = 0; c < s->n_cracks; c++)
    if (!s->ins.adaptive || s->ins.active_flag[c]) add_crack_stiffness(s, c);
  s->dt_crack = INFINITY;
  for (int64_t n = 0; n < s->n_nodes; n++) s->dt_crack = fmin(s->dt_crack, crack_node_step(s, n));
  combine_limits(s);
  s->dt = s->dt0 = s->dt_prev = s->dt_vel = s->scene->run.safety_factor * s->dt_stable;
  s->time_base = 0, s->step_base = 0;
  s->dt_changes = 0, s->dt_first_change_time = NAN;
  s->inertia_budget = (s->dt / s->dt_stable) * (s->dt / s->dt_stable);
  (void)viscous_inertia_set(s, s->inertia_budget); /* nothing moves yet */
  s->quality.minimal_viscous_inertia = s->scene->minimal_viscous_inertia;
}

int stable_step_follow(fdem_sim *s, const int64_t *added, int64_t n_added)
{
  double before = s->dt_crack;
  for (int64_t i = 0; i < n_added; i++) {
    add_crack_stiffness(s, added[i]);
    for (int side = 0; side < 2; side++)
      for (int j = 0; j < 3; j++) s->dt_crack = fmin(s->dt_crack, crack_node_step(s, s->model->cracks[added[i]].node[side][j]));
  }
  if (!(s->dt_crack < before)) return 0;
  combine_limits(s);
  double need = s->scene->run.safety_factor * s->dt_stable;
  if (need >= s->dt) return 0;
  /* Down to what the elements need, no further: a fall costs two passes
   * over the nodes' effective masses (a few ms on the seed mesh) and a
   * booked energy term, and the step falls only when a new element lowers
   * the smallest node limit, tens of times in a run. */
  double dt = need;
  s->time_base = s->time, s->step_base = s->step;
  s->dt = dt;
  s->dt_vel = 0.5 * (s->dt_prev + dt);
  if (s->dt_changes++ == 0) s->dt_first_change_time = s->time;
  return 1;
}

/* The viscous term's inertia. The update is stable when
 *   M_eff >= dt^2/4 K + dt/2 C
 * (the lagged-velocity central difference: E' = 1/2 v+ (M_eff - dt^2/4 K -
 * dt/2 C) v+ + 1/2 xbar K xbar does not grow; one mode: m >= dt^2 k / 4 +
 * dt c / 2). The stiffnesses take budget M at most (budget >= (dt /
 * dt_stable)^2), the contact springs 1/8 M (capped at m / (4 dt^2) per
 * node, a pair's spring coupling two nodes doubles it), the contact dashpot
 * 1/2 M (capped at m_i / (2 count_i dt) per pair, contact.c), both only on nodes of faces that can
 * become free, and C <= diag(d) (d bounds C's rows). "full" adds dt d to
 * every node (the default); "minimal" gives each node
 * max(m, (budget + kappa) m + dt d / 2), often m. The largest m_eff / m is
 * the run's damping_mass_factor (the budget only grows). */
double viscous_inertia_set(fdem_sim *s, double budget)
{
  double added = 0; /* the kinetic energy the change of inertia adds, 1/2 (m_eff' - m_eff) |v|^2 */
  const contact_state *c = &s->contact;
  double kappa = c->enabled ? 1.0 / 8 + (c->damping_ratio > 0 ? 0.5 : 0.0) : 0.0;
  int minimal = s->scene->minimal_viscous_inertia;
  if (minimal && c->enabled && !s->contact_node) { /* once, at creation */
    s->contact_node = calloc((size_t)s->n_nodes + 1, 1);
    for (int64_t f = 0; s->contact_node && f < c->n_faces; f++)
      for (int k = 0; k < 3; k++) s->contact_node[c->face_node[3 * f + k]] = 1;
  }
  double factor = s->quality.damping_mass_factor > 1 ? s->quality.damping_mass_factor : 1;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    double m = s->mass[n], dd = s->dt_vel * s->damp_diag[n];
    double need = budget + (!s->contact_node || s->contact_node[n] ? kappa : 0.0);
    double meff = minimal ? fmax(m, need * m + 0.5 * dd) : m + dd, inv = 1.0 / meff;
    meff = 1.0 / inv; /* the node pass's energies: no divide there */
    int64_t v = moving_node(s, n); /* a group's members move with its leader (group_gather.c) */
    added += 0.5 * (meff - s->mass_eff[n]) * (s->vx[v] * s->vx[v] + s->vy[v] * s->vy[v] + s->vz[v] * s->vz[v]);
    s->inv_mass_eff[n] = inv;
    s->mass_eff[n] = meff;
    if (m > 0) factor = fmax(factor, meff / m);
  }
  s->inertia_budget = budget;
  s->quality.damping_mass_factor = factor;
  groups_refresh_masses(s);
  return added;
}
