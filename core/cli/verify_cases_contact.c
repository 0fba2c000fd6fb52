/* Verification cases of contact between separately meshed bodies: each
 * body meshed by Gmsh on its own (other element sizes, one turned against
 * the other), so that no node of one lies on a node of the other.
 *  - a block sliding down a tilted slab: a = g (sin theta - cos theta tan phi);
 *  - a block hitting a resting block: the total momentum after the impact
 *    is the striker's before it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h" /* velocities set by hand, the block's nodes read */
#include "verify.h"

/* The rock of the contact tests: no viscous damping (its semi-implicit
 * update adds inertia to bodies moving whole), a light contact dashpot
 * against the chatter of the stiff contact springs (docs/contact.md). */
#define CONTACT_ROCK                                                                                              \
  "\"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"                        \
  " \"tensile_strength\": 5e6, \"cohesion\": 20e6, \"mode_I_fracture_energy\": 10, \"mode_II_fracture_energy\": 100," \
  " \"friction_angle_deg\": %g, \"normal_contact_penalty\": 200e9, \"tangential_contact_penalty\": 200e9,"      \
  " \"fracture_penalty\": 100e9, \"contact_damping_ratio\": 0.1}"

/* A second body for the scene's mesh: a cube of side `size` meshed at h,
 * turned by `turn_deg` about axis `axis` (0 x, 2 z) through its centre and
 * moved to `center`, appended as the volume `name`. */
typedef struct extra_body {
  double size, h, turn_deg, center[3];
  int axis;
  const char *name;
} extra_body;

static int append_body(fdem_mesh *m, void *ctx)
{
  const extra_body *b = ctx;
  char text[1024];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box\", \"size\": [%.17g, %.17g, %.17g]}, \"mesh\": {\"size_far\": %.17g},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27},"
           " \"run\": {\"end_time\": 1}}",
           b->size, b->size, b->size, b->h);
  fdem_scene sc;
  fdem_diagnostics d = {0};
  fdem_error err = {0};
  fdem_mesh add = {0};
  int rc = fdem_scene_load(&sc, text, strlen(text), NULL, NULL, &d) == FDEM_OK ? 0 : -1;
  fdem_diagnostics_free(&d);
  if (rc == 0) {
    rc = fdem_mesh_generate(&sc, &add, &err) == FDEM_OK ? 0 : -1;
    fdem_scene_free(&sc);
  }
  double *xyz = rc ? NULL : realloc(m->xyz, (size_t)(m->n_nodes + add.n_nodes) * 3 * sizeof *xyz);
  if (xyz) m->xyz = xyz;
  int64_t *tets = xyz ? realloc(m->tets, (size_t)(m->n_tets + add.n_tets) * 4 * sizeof *tets) : NULL;
  if (tets) m->tets = tets;
  int32_t *vol = tets ? realloc(m->tet_volume, (size_t)(m->n_tets + add.n_tets) * sizeof *vol) : NULL;
  if (vol) m->tet_volume = vol;
  char(*names)[FDEM_NAME_MAX] = vol ? realloc(m->volume_names, (size_t)(m->n_volumes + 1) * FDEM_NAME_MAX) : NULL;
  if (!names) {
    fdem_mesh_free(&add);
    return -1;
  }
  m->volume_names = names;
  snprintf(names[m->n_volumes], FDEM_NAME_MAX, "%s", b->name);
  double a = b->turn_deg * M_PI / 180, c = cos(a), s = sin(a);
  int i = b->axis == 0 ? 1 : 0, j = b->axis == 0 ? 2 : 1; /* the plane of the turn */
  for (int64_t n = 0; n < add.n_nodes; n++) {
    double p[3] = {add.xyz[3 * n], add.xyz[3 * n + 1], add.xyz[3 * n + 2]}, q[3] = {p[0], p[1], p[2]};
    q[i] = c * p[i] - s * p[j], q[j] = s * p[i] + c * p[j];
    for (int k = 0; k < 3; k++) m->xyz[3 * (m->n_nodes + n) + k] = q[k] + b->center[k];
  }
  for (int64_t t = 0; t < add.n_tets; t++) {
    for (int k = 0; k < 4; k++) m->tets[4 * (m->n_tets + t) + k] = add.tets[4 * t + k] + m->n_nodes;
    m->tet_volume[m->n_tets + t] = m->n_volumes;
  }
  m->n_nodes += add.n_nodes, m->n_tets += add.n_tets, m->n_volumes++;
  free(m->node_tag), free(m->tet_tag); /* a file's tags, which the added body has none of */
  m->node_tag = m->tet_tag = NULL;
  fdem_mesh_free(&add);
  return 0;
}

/* Mass and mean velocity along x of the body of volume `vol`: each tet's
 * lumped corner masses, so each node counts with its own mass. */
static double body_velocity_x(const fdem_sim *s, int vol, double *mass)
{
  double p = 0, m = 0, rho = s->scene->material.density;
  for (int64_t t = 0; t < s->n_tets; t++) {
    if (s->model->tet_volume[t] != vol) continue;
    for (int k = 0; k < 4; k++) {
      double share = rho * s->tc.volume0[t] / 4;
      p += share * s->vx[s->model->tet[4 * t + k]], m += share;
    }
  }
  if (mass) *mass = m;
  return m > 0 ? p / m : NAN;
}

static int advance(verify_world *w, int64_t steps, verify_row *row)
{
  fdem_error err = {0};
  if (fdem_sim_advance(w->sim, steps, NULL, &err) == FDEM_OK) return 0;
  snprintf(row->note, sizeof row->note, "%.150s", err.message);
  row->failed = 1;
  return -1;
}

/* A 40 mm cube meshed at h, turned 25 degrees about the vertical, resting
 * on a 120 x 120 x 40 mm slab meshed at 1.4 h (held by its base), gravity
 * tilted by 30 degrees; phi = 23 degrees. The block's mean velocity along
 * the slope, sampled from 10 to 40 ms, fitted by a line: its slope is the
 * acceleration. */
int verify_block_on_slab(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  const double g = 9.81, theta = 30 * M_PI / 180, phi = 23, L = 0.04;
  char text[4096], mat[1024];
  snprintf(mat, sizeof mat, CONTACT_ROCK, phi);
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.12, 0.12, 0.04]}, \"mesh\": {\"size_far\": %.17g}, %s,"
           " \"gravity\": [%.17g, 0, %.17g], \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_zmin\"}],"
           " \"contact\": {\"type\": \"all\"}, \"run\": {\"end_time\": 1, \"safety_factor\": %g}}",
           1.4 * h, mat, g * sin(theta), -g * cos(theta), safety);
  extra_body block = {L, h, 25, {0, 0, 0.02 + L / 2}, 2, "block"};
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make_with(&w, text, row, append_body, &block)) return -1;
  int vol = w.model.n_volumes - 1, rc = 0;
  enum { SAMPLES = 60 };
  double T1 = 0.01, T2 = 0.04, ts[SAMPLES], vs[SAMPLES];
  int64_t chunk = (int64_t)ceil((T2 - T1) / SAMPLES / w.sim->dt);
  rc = advance(&w, (int64_t)ceil(T1 / w.sim->dt), row);
  for (int i = 0; i < SAMPLES && rc == 0; i++) {
    rc = advance(&w, chunk, row);
    ts[i] = w.sim->time, vs[i] = body_velocity_x(w.sim, vol, NULL);
  }
  if (rc == 0) {
    double st = 0, sv = 0, stt = 0, stv = 0;
    for (int i = 0; i < SAMPLES; i++) st += ts[i], sv += vs[i], stt += ts[i] * ts[i], stv += ts[i] * vs[i];
    row->value = (SAMPLES * stv - st * sv) / (SAMPLES * stt - st * st);
    fdem_status_report r;
    fdem_sim_report(w.sim, &r);
    snprintf(row->note, sizeof row->note, "%lld pairs touching, energy error %.1e", (long long)r.contacts,
             r.energy.balance_error);
  }
  row->expected = g * (sin(theta) - cos(theta) * tan(phi * M_PI / 180));
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}

/* A 40 mm cube meshed at h strikes at 0.5 m/s a resting one meshed at
 * 1.4 h and turned 30 degrees about the line of impact (its edges cross
 * the striker's faces), 0.5 mm apart, no gravity. The total momentum
 * through the impact and the rebound is the striker's: contact forces are
 * equal and opposite pair by pair. */
int verify_collision(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  const double L = 0.04, gap = 0.0005, v0 = 0.5;
  char text[4096], mat[1024];
  snprintf(mat, sizeof mat, CONTACT_ROCK, 23.0);
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box\", \"size\": [%.17g, %.17g, %.17g], \"center\": [%.17g, 0, 0]},"
           " \"mesh\": {\"size_far\": %.17g}, %s, \"contact\": {\"type\": \"all\"},"
           " \"run\": {\"end_time\": 1, \"safety_factor\": %g}}",
           L, L, L, -L / 2 - gap / 2, h, mat, safety);
  extra_body target = {L, 1.4 * h, 30, {L / 2 + gap / 2, 0.003, 0.002}, 0, "target"};
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make_with(&w, text, row, append_body, &target)) return -1;
  fdem_sim *s = w.sim;
  int striker = 0;
  double m_striker = 0;
  for (int64_t t = 0; t < s->n_tets; t++)
    if (s->model->tet_volume[t] == striker)
      for (int k = 0; k < 4; k++) s->vx[s->model->tet[4 * t + k]] = v0;
  body_velocity_x(s, striker, &m_striker);
  /* Half-step velocities set by hand: their kinetic energy (of the update's
   * mass, as the energy balance counts it) is the energy at t = 0. */
  for (int64_t n = 0; n < s->n_nodes; n++) s->energy.initial += 0.5 * s->mass_eff[n] * s->vx[n] * s->vx[n];
  /* They meet after gap / v0 = 1 ms; the impact lasts about 2 L / c_p ~ 40 us. */
  int rc = advance(&w, (int64_t)ceil(1.4e-3 / s->dt), row);
  double m_target = 0, v_striker = body_velocity_x(s, striker, NULL), v_target = body_velocity_x(s, 1, &m_target);
  row->value = m_striker * v_striker + m_target * v_target;
  row->expected = m_striker * v0;
  if (rc == 0) {
    fdem_status_report r;
    fdem_sim_report(s, &r);
    snprintf(row->note, sizeof row->note, "velocities after %+.4f, %+.4f m/s; energy error %.1e", v_striker, v_target,
             r.energy.balance_error);
    if (!(v_target > 0)) snprintf(row->note, sizeof row->note, "the target did not move: no impact");
  }
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}
