/* Verification cases of the solid: static cavities (Lame), P-waves with and
 * without crack elements, a bar pulled apart. Closed forms in
 * docs/verification.md. */
#include <math.h>
#include <stdio.h>

#include "verify.h"

static const double E = 10e9, nu = 0.27, rho = 2300;

/* Octant of a sphere (centre on the box corner, the cut faces on rollers)
 * or a quarter of a slab that a cylinder runs through (plane strain), the
 * pressure ramped and held while mass-proportional damping removes the
 * dynamic response. */
static int lame(double h, double safety, verify_row *row, int sphere)
{
  /* b: the half-width of the full box. The cylinder's box is a square, not
   * a circle: its corners make the body slightly stiffer than the closed
   * form's circle of radius b; at b = 0.2 m that is at most 0.2% (the
   * finite-b term of u(a) is 0.37%, a circle through the corners would
   * halve it). The sphere's term is (a/b)^3: 0.1% at b = 0.1 m. */
  const double p = 1e6, a = 0.01, b = sphere ? 0.1 : 0.2;
  char text[4096];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [%g, %g, %g], \"center\": [%g, %g, %g],"
           "  \"cavity\": {\"shape\": \"%s\", \"radius\": %g%s, \"center\": [0, 0, 0]}},"
           " \"mesh\": {\"size_near\": %g, \"size_far\": %g, \"grading_start\": %g, \"grading_end\": %g},"
           " \"material\": {\"density\": %g, \"youngs_modulus\": %g, \"poissons_ratio\": %g},"
           " \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"%s\","
           "   \"value\": {\"times\": [0, 5e-4], \"values\": [0, %g]}},"
           "  {\"type\": \"fixed\", \"surface\": \"box_xmin\", \"components\": [\"x\"]},"
           "  {\"type\": \"fixed\", \"surface\": \"box_ymin\", \"components\": [\"y\"]},"
           "  {\"type\": \"fixed\", \"surface\": \"box_zmin\", \"components\": [\"z\"]} %s],"
           " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000},"
           " \"run\": {\"end_time\": 2.5e-3, \"safety_factor\": %g}}",
           b, b, sphere ? b : 0.01, b / 2, b / 2, sphere ? b / 2 : 0.005, sphere ? "sphere" : "cylinder", a, sphere ? "" : ", \"length\": 0.05", h, sphere ? 0.03 : 0.01,
           sphere ? 0.01 : 0.0, sphere ? 0.07 : 0.14, rho, E, nu, sphere ? "cavity" : "cavity_wall", p,
           sphere ? "" : ", {\"type\": \"fixed\", \"surface\": \"box_zmax\", \"components\": [\"z\"]}", safety);
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make(&w, text, row)) return -1;
  const char *surf[] = {"cavity"};
  const fdem_model *m = &w.model;
  double v0 = fdem_sim_cavity_volume(w.sim, surf, 1);
  int rc = verify_world_run(&w, row);
  if (sphere) {
    /* dV/V = 3 u(a) / a, u(a) = p a [(1+nu) b^3 + 2(1-2nu) a^3] / (2 E (b^3 - a^3)) */
    row->value = fdem_sim_cavity_volume(w.sim, surf, 1) / v0 - 1;
    row->expected = 3 * p * ((1 + nu) * b * b * b + 2 * (1 - 2 * nu) * a * a * a) / (2 * E * (b * b * b - a * a * a));
  } else {
    /* mean radial displacement of the wall; u(a) = p a (1+nu) [b^2 + (1-2nu) a^2] / (E (b^2 - a^2)) */
    int sid = fdem_model_find_surface(m, "cavity_wall");
    const double *x = fdem_sim_positions(w.sim, 0), *y = fdem_sim_positions(w.sim, 1);
    double sum = 0;
    int64_t count = 0;
    for (int64_t f = m->surface_offset[sid]; f < m->surface_offset[sid + 1]; f++)
      for (int k = 0; k < 3; k++, count++) {
        int64_t n = m->faces[f].node[k];
        double r0 = hypot(m->x0[n], m->y0[n]);
        sum += (x[n] * m->x0[n] + y[n] * m->y0[n]) / r0 - r0;
      }
    row->value = sum / (double)count;
    row->expected = p * a * (1 + nu) * (b * b + (1 - 2 * nu) * a * a) / (E * (b * b - a * a));
  }
  if (rc == 0) snprintf(row->note, sizeof row->note, "a/h = %.3g", a / h);
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}

int verify_lame_sphere(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  return lame(h, safety, row, 1);
}

int verify_lame_cylinder(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  return lame(h, safety, row, 0);
}

/* Mean x velocity of the nodes within `half` of the section at x. */
static double section_velocity(const verify_world *w, double x, double half)
{
  const double *vx = fdem_sim_velocities(w->sim, 0);
  double sum = 0;
  int64_t n = 0;
  for (int64_t i = 0; i < w->model.n_nodes; i++)
    if (fabs(w->model.x0[i] - x) < half) sum += vx[i], n++;
  return n ? sum / (double)n : 0;
}

/* A velocity step into a bar on rollers (uniaxial strain): the front, where
 * the section velocity crosses v0/2, travels at c_p = sqrt((lambda + 2 mu) /
 * rho); timed between two stations so that the ramp's start-up cancels.
 * With crack elements on every face the rock is softer by their penalty. */
static int p_wave(double h, double safety, verify_row *row, int cracks)
{
  const double v0 = 0.01, ramp = 2e-6, xa = -0.1, xb = 0.1;
  char text[4096];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.4, 0.02, 0.02]}, \"mesh\": {\"size_far\": %g},"
           " \"material\": {\"density\": %g, \"youngs_modulus\": %g, \"poissons_ratio\": %g %s}, %s"
           " \"boundary_conditions\": [{\"type\": \"velocity\", \"surface\": \"box_xmin\", \"component\": \"x\","
           "   \"value\": {\"times\": [0, %g], \"values\": [0, %g]}},"
           "  {\"type\": \"fixed\", \"surface\": \"box_ymin\", \"components\": [\"y\"]},"
           "  {\"type\": \"fixed\", \"surface\": \"box_ymax\", \"components\": [\"y\"]},"
           "  {\"type\": \"fixed\", \"surface\": \"box_zmin\", \"components\": [\"z\"]},"
           "  {\"type\": \"fixed\", \"surface\": \"box_zmax\", \"components\": [\"z\"]}],"
           " \"run\": {\"end_time\": 1.8e-4, \"safety_factor\": %g}}",
           h, rho, E, nu,
           cracks ? ", \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
                    " \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"
                    " \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9"
                  : "",
           cracks ? "\"breakable\": {\"type\": \"all\"}," : "", ramp, v0, safety);
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make(&w, text, row)) return -1;
  double ta = -1, tb = -1;
  fdem_error err = {0};
  int rc = 0;
  while (!fdem_sim_done(w.sim) && tb < 0 && rc == 0) {
    if (fdem_sim_advance(w.sim, 1, NULL, &err) != FDEM_OK) {
      snprintf(row->note, sizeof row->note, "%.150s", err.message);
      row->failed = 1, rc = -1;
    }
    fdem_status_report r;
    fdem_sim_report(w.sim, &r);
    if (ta < 0 && section_velocity(&w, xa, 0.5 * h) >= v0 / 2) ta = r.time;
    if (tb < 0 && section_velocity(&w, xb, 0.5 * h) >= v0 / 2) tb = r.time;
  }
  row->expected = sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) / rho);
  row->value = ta > 0 && tb > 0 ? (xb - xa) / (tb - ta) : NAN;
  if (cracks && rc == 0) {
    fdem_status_report r;
    fdem_sim_report(w.sim, &r);
    snprintf(row->note, sizeof row->note, "p_f = 10 E; compliance_factor (E_eff/E, dilute) %.3f", r.quality.compliance_factor);
  }
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}

int verify_p_wave(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  return p_wave(h, safety, row, 0);
}

int verify_p_wave_cracks(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  return p_wave(h, safety, row, 1);
}

/* A bar pulled slowly from a fixed end breaks at f_t times its section: the
 * peak reaction (Mode I; faces of an unstructured mesh lie at all angles, so
 * the real crack surface is rougher than the section). */
int verify_tension_bar(const verify_case *vc, double h, double safety, verify_row *row)
{
  (void)vc;
  const double f_t = 0.5e6, W = 0.02;
  char text[4096];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, %g, %g]}, \"mesh\": {\"size_far\": %g},"
           " \"material\": {\"density\": %g, \"youngs_modulus\": %g, \"poissons_ratio\": %g, \"damping_ratio\": 0.5,"
           "  \"tensile_strength\": %g, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
           "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"
           "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
           " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_xmin\"},"
           "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\","
           "    \"value\": {\"times\": [0, 1e-4], \"values\": [0, 0.005]}}],"
           " \"breakable\": {\"type\": \"all\"},"
           " \"damping\": {\"mass_proportional_ratio\": 0.5, \"mass_proportional_frequency\": 10000},"
           " \"run\": {\"end_time\": 2e-3, \"safety_factor\": %g}}",
           W, W, h, rho, E, nu, f_t, safety);
  verify_world w;
  double clocks[2];
  verify_clock_start(clocks);
  if (verify_world_make(&w, text, row)) return -1;
  fdem_error err = {0};
  double peak = 0;
  int rc = 0;
  while (!fdem_sim_done(w.sim) && rc == 0) {
    if (fdem_sim_advance(w.sim, 1, NULL, &err) != FDEM_OK) {
      snprintf(row->note, sizeof row->note, "%.150s", err.message);
      row->failed = 1, rc = -1;
    }
    fdem_status_report r;
    fdem_sim_report(w.sim, &r);
    peak = fmax(peak, r.reactions[1].force[0]); /* the pulled end's constraint */
  }
  row->value = peak;
  row->expected = f_t * W * W;
  fdem_status_report r;
  fdem_sim_report(w.sim, &r);
  if (rc == 0)
    snprintf(row->note, sizeof row->note, "%lld broken (I %lld, II %lld, mixed %lld)", (long long)r.n_events,
             (long long)r.broken[0], (long long)r.broken[1], (long long)r.broken[2]);
  verify_row_cost(row, &w, clocks);
  verify_world_free(&w);
  return rc;
}
