/* Verification cases of fracture and fluid: one crack element broken in
 * Mode I and Mode II (work of separation = G A), Sneddon's pressurized penny
 * crack, and the pressure rise of a fluid-filled cavity. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sim_internal.h" /* one crack element driven by hand: its forces and state */
#include "verify.h"

static const double E = 10e9, nu_rock = 0.27;

/* Two tets on either side of one triangle in z = 0 (edges ~1 cm), side 1
 * moved rigidly along `dir` in `increments` equal steps to past full
 * softening; the work of the element's force is integrated by the
 * trapezoid rule. Mode I opens along the normal, Mode II slides in-plane. */
static int crack_energy(double increments, verify_row *row, int normal)
{
  const double f_t = 0.5e6, coh = 1e6, G_I = 0.1, G_II = 1.0;
  char text[2048];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.1, 0.1]}, \"mesh\": {\"size_far\": 0.05},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": %g, \"poissons_ratio\": %g,"
           "  \"tensile_strength\": %g, \"cohesion\": %g, \"mode_I_fracture_energy\": %g,"
           "  \"mode_II_fracture_energy\": %g, \"friction_angle_deg\": 30, \"normal_contact_penalty\": 200e9,"
           "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
           " \"breakable\": {\"type\": \"all\"}, \"run\": {\"end_time\": 1}}",
           E, nu_rock, f_t, coh, G_I, G_II);
  double clocks[2];
  verify_clock_start(clocks);
  verify_world w;
  memset(&w, 0, sizeof w);
  fdem_diagnostics d = {0};
  fdem_error err = {0};
  static double xyz[] = {0, 0, 0, 0.01, 0, 0, 0, 0.01, 0, 0.003, 0.003, 0.01, 0.003, 0.003, -0.01};
  static int64_t tets[] = {0, 1, 2, 3, 0, 2, 1, 4};
  static int32_t vol[] = {-1, -1};
  fdem_mesh mesh = {.n_nodes = 5, .xyz = xyz, .n_tets = 2, .tets = tets, .tet_volume = vol};
  int ok = fdem_scene_load(&w.scene, text, strlen(text), NULL, NULL, &d) == FDEM_OK &&
           fdem_model_build(&mesh, &w.scene, &w.model, &err) == FDEM_OK &&
           fdem_sim_create(&w.scene, &w.model, &w.sim, &err) == FDEM_OK && w.model.n_cracks == 1;
  fdem_diagnostics_free(&d);
  if (!ok) {
    snprintf(row->note, sizeof row->note, "two-tet world: %.140s", err.message);
    row->failed = 1;
    fdem_sim_destroy(w.sim);
    fdem_model_free(&w.model);
    fdem_scene_free(&w.scene);
    return -1;
  }
  fdem_sim *s = w.sim;
  const crack_params *cp = &s->crack_par[0];
  const fdem_crack_element *ce = &w.model.cracks[0];
  double A = s->crack_area0[0];
  int64_t t1 = ce->tet[1], apex = -1;
  for (int k = 0; k < 4; k++)
    if (w.model.z0[w.model.tet[4 * t1 + k]] != 0) apex = w.model.tet[4 * t1 + k];
  double n[3] = {0, 0, w.model.z0[apex] > 0 ? 1 : -1}, e[3] = {1, 0, 0};
  const double *dir = normal ? n : e;
  double f = normal ? f_t : coh, G = normal ? G_I : G_II;
  double peak = 2 * f / cp->k, tail = (G - 2.0 / 3.0 * f * peak) / (s->softening_integral * f);
  double top = 1.05 * (peak + tail), prev = 0, work = 0, last_f = 0;
  int steps = (int)increments;
  for (int i = 1; i <= steps; i++) {
    double o = top * i / steps;
    for (int k = 0; k < 4; k++) {
      int64_t nd = w.model.tet[4 * t1 + k];
      s->x[nd] = w.model.x0[nd] + o * dir[0];
      s->y[nd] = w.model.y0[nd] + o * dir[1];
      s->z[nd] = w.model.z0[nd] + o * dir[2];
      s->vx[nd] = (o - prev) * dir[0] / s->dt, s->vy[nd] = (o - prev) * dir[1] / s->dt;
      s->vz[nd] = (o - prev) * dir[2] / s->dt;
    }
    s->step++;
    crack_forces(s);
    crack_collect_events(s);
    const double *slot = s->corner_force + 12 * s->n_tets;
    double fmag = 0; /* the element's force on side 1, along dir (side 1 takes side 0's slots negated) */
    for (int k = 0; k < 3; k++)
      for (int dd = 0; dd < 3; dd++) fmag += slot[3 * k + dd] * dir[dd];
    work += 0.5 * (fmag + last_f) * (o - prev);
    last_f = fmag, prev = o;
  }
  row->value = work / A;
  row->expected = G;
  snprintf(row->note, sizeof row->note, "%s; broke %s", normal ? "opening" : "sliding",
           s->n_events == 1 ? fdem_fracture_mode_name(s->events[0].mode) : "not");
  if (s->n_events != 1) row->failed = 1;
  verify_row_cost(row, &w, clocks);
  row->steps = steps;
  fdem_sim_destroy(w.sim);
  fdem_model_free(&w.model);
  fdem_scene_free(&w.scene);
  return row->failed ? -1 : 0;
}

int verify_crack_mode_I(const verify_case *vc, double level, double safety, verify_row *row)
{
  (void)vc, (void)safety;
  return crack_energy(level, row, 1);
}

int verify_crack_mode_II(const verify_case *vc, double level, double safety, verify_row *row)
{
  (void)vc, (void)safety;
  return crack_energy(level, row, 0);
}

/* Sneddon (1946): a penny crack of radius a under pressure P opens by
 * V = 16 (1 - nu^2) P a^3 / (3 E). An initial wet crack of a = 50 mm at the
 * centre of a 0.4 m cube, the pressure ramped and held; the whole mesh
 * scales with h (size h within 5 h of the disc, graded to 8 h). */
int verify_penny(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  const double nu = 0.25, P = 1e6, a = 0.05;
  char text[4096];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.4, 0.4, 0.4]},"
           " \"mesh\": {\"size_near\": %g, \"size_far\": %g, \"grading_start\": %g, \"grading_end\": 0.15},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": %g, \"poissons_ratio\": %g,"
           "  \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
           "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 30, \"normal_contact_penalty\": 200e9,"
           "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
           " \"initial_cracks\": [{\"center\": [0, 0, 0], \"normal\": [0, 0, 1], \"radius\": %g}],"
           " \"fluid\": {\"bulk_modulus\": 2.2e9, \"reference_density\": 1000,"
           "   \"injection\": {\"type\": \"pressure\", \"pressure\": {\"times\": [0, 3e-4], \"values\": [0, %g]}}},"
           " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 2000},"
           " \"run\": {\"end_time\": 8e-4, \"safety_factor\": %g}}",
           h, 8 * h, 5 * h, E, nu, a, P, safety);
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make(&w, text, row)) return -1;
  int rc = verify_world_run(&w, row);
  fdem_status_report r;
  fdem_sim_report(w.sim, &r);
  row->value = r.volume;
  row->expected = 16 * (1 - nu * nu) * P * a * a * a / (3 * E);
  if (rc == 0) snprintf(row->note, sizeof row->note, "a/h = %.3g, %lld wet crack elements", a / h, (long long)r.wet_cracks);
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}

/* A fluid-filled sphere cavity (radius a = 10 mm, continuum) injected at a
 * rate ramped in and then held until static: P rises with
 * dP / d(ln m) = K Kc / (K + Kc), Kc = 4G/3 for a sphere in an infinite body
 * (the 0.2 m box changes it by (a/b)^3 = 1e-3). */
int verify_pressure_slope(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  const double K = 2.2e9, G = E / (2 * (1 + nu_rock));
  char text[4096];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.2, 0.2, 0.2],"
           "  \"cavity\": {\"shape\": \"sphere\", \"radius\": 0.01}},"
           " \"mesh\": {\"size_near\": %g, \"size_far\": 0.03, \"grading_start\": 0.01, \"grading_end\": 0.07},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": %g, \"poissons_ratio\": %g},"
           " \"fluid\": {\"bulk_modulus\": %g, \"reference_density\": 1000, \"wetted_surfaces\": [\"cavity\"],"
           "   \"injection\": {\"type\": \"rate\", \"rate\": {\"times\": [0, 1e-3, 1.0001e-3], \"values\": [4e-9, 4e-9, 0]}}},"
           " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000},"
           " \"run\": {\"end_time\": 2.5e-3, \"safety_factor\": %g}}",
           h, E, nu_rock, K, safety);
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make(&w, text, row)) return -1;
  fdem_status_report r0;
  fdem_sim_report(w.sim, &r0);
  int rc = verify_world_run(&w, row);
  fdem_status_report r;
  fdem_sim_report(w.sim, &r);
  double Kc = 4 * G / 3;
  row->value = r.pressure / log(r.mass / r0.mass);
  row->expected = K * Kc / (K + Kc);
  snprintf(row->note, sizeof row->note, "a/h = %.3g", r.quality.cavity_a_over_h);
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}

/* A toughness-dominated radial hydraulic fracture (Savitski and Detournay
 * 2002; the fluid here has no viscosity, which is that regime's limit):
 * R(t) = 0.8546 (E' Q t / K')^(2/5), p = 0.3004 (K'^6 / (E' Q t))^(1/5),
 * K' = 4 sqrt(2/pi) K_Ic, K_Ic = sqrt(E' G_Ic). Fluid injected at Q into a
 * small sphere cavity (5 mm) whose breakdown starts the crack; crack
 * elements only in a slab |z| < h about the plane z = 0, so that it grows
 * radially (its path zigzags through the slab's tets). Brittle: l_ch =
 * 4.3 mm against R ~ 50 mm. The radius measured is the front's, the
 * farthest broken element from the axis, at t = 1 ms. */
int verify_radial_hf(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  const double nu = 0.25, G_I = 0.1, Q = 1e-5, t_end = 1e-3;
  char text[4096];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.3, 0.3, 0.3],"
           "  \"cavity\": {\"shape\": \"sphere\", \"radius\": 0.005}},"
           " \"mesh\": {\"size_near\": %g, \"size_far\": 0.03, \"grading_start\": 0.06, \"grading_end\": 0.14},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": %g, \"poissons_ratio\": %g, \"damping_ratio\": 1.0,"
           "  \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": %g,"
           "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 30, \"normal_contact_penalty\": 100e9,"
           "  \"tangential_contact_penalty\": 100e9, \"fracture_penalty\": 100e9},"
           " \"fluid\": {\"bulk_modulus\": 2.2e9, \"reference_density\": 1000, \"injection\": {\"type\": \"rate\", \"rate\": %g}},"
           " \"breakable\": {\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.2,"
           "   \"clip_box\": {\"min\": [-0.2, -0.2, %g], \"max\": [0.2, 0.2, %g]}},"
           " \"run\": {\"end_time\": %g, \"safety_factor\": %g}}",
           h, E, nu, G_I, Q, -h, h, t_end, safety);
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make(&w, text, row)) return -1;
  int rc = verify_world_run(&w, row);
  fdem_status_report r;
  fdem_sim_report(w.sim, &r);
  double front = 0;
  for (int64_t i = 0; i < r.n_events; i++) front = fmax(front, hypot(r.events[i].centroid[0], r.events[i].centroid[1]));
  double Ep = E / (1 - nu * nu), K_Ic = sqrt(Ep * G_I), Kp = 4 * sqrt(2 / M_PI) * K_Ic, V = Q * t_end;
  row->value = front;
  row->expected = 0.8546 * pow(Ep * V / Kp, 0.4);
  double p_sd = 0.3004 * pow(pow(Kp, 6) / (Ep * V), 0.2);
  snprintf(row->note, sizeof row->note, "p %.3g MPa (S-D %.3g MPa), %lld broken", r.pressure / 1e6, p_sd / 1e6,
           (long long)r.n_events);
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}
