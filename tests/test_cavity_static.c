/* Static pressurized cavities against closed forms (verification.md), on
 * continuum meshes, at three resolutions: the error must be within 2% on the
 * finest (a/h = 10) and must decrease with refinement.
 *   sphere, radius a, outer radius b:  dV/V = 3 u(a)/a,
 *     u(a) = p a [(1+nu) b^3 + 2(1-2nu) a^3] / (2 E (b^3 - a^3))
 *   long cylinder (plane strain):
 *     u(a) = p a (1+nu) [b^2 + (1-2nu) a^2] / (E (b^2 - a^2))
 * Symmetry models: the sphere is an octant (cavity centre on the box corner,
 * the three cut faces on rollers), the cylinder a quarter of a slab that the
 * hole runs through, z held on both faces (plane strain exactly). b is the
 * half-width of the full box; its corners make the real body slightly
 * stiffer, well below the tolerance. The octant's cavity volume is exact from
 * the cavity faces alone: x . n = 0 on symmetry planes through the origin.
 * Quasi-static: the pressure is ramped, then held while mass-proportional
 * damping (critical near the lowest modes) removes the dynamic response.
 */
#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

static const double E = 10e9, nu = 0.27, p = 1e6, a = 0.01, b = 0.1;

/* Runs the scene and returns the measured quantity: relative volume change of
 * the cavity (sphere) or mean radial displacement of the wall (cylinder). */
static double run_case(const char *shape, double near, double *tets)
{
  int sphere = shape[0] == 's';
  char text[4096];
  if (sphere)
    snprintf(text, sizeof text,
             "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.1, 0.1, 0.1], \"center\": [0.05, 0.05, 0.05],"
             "  \"cavity\": {\"shape\": \"sphere\", \"radius\": %g, \"center\": [0, 0, 0]}},"
             " \"mesh\": {\"size_near\": %g, \"size_far\": 0.03, \"grading_start\": 0.01, \"grading_end\": 0.07},"
             " \"material\": {\"density\": 2300, \"youngs_modulus\": %g, \"poissons_ratio\": %g},"
             " \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"cavity\","
             "   \"value\": {\"times\": [0, 5e-4], \"values\": [0, %g]}},"
             "  {\"type\": \"fixed\", \"surface\": \"box_xmin\", \"components\": [\"x\"]},"
             "  {\"type\": \"fixed\", \"surface\": \"box_ymin\", \"components\": [\"y\"]},"
             "  {\"type\": \"fixed\", \"surface\": \"box_zmin\", \"components\": [\"z\"]}],"
             " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000},"
             " \"run\": {\"end_time\": 2.5e-3}}",
             a, near, E, nu, p);
  else
    snprintf(text, sizeof text,
             "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.1, 0.1, 0.01], \"center\": [0.05, 0.05, 0.005],"
             "  \"cavity\": {\"shape\": \"cylinder\", \"radius\": %g, \"length\": 0.05, \"center\": [0, 0, 0]}},"
             " \"mesh\": {\"size_near\": %g, \"size_far\": 0.01, \"grading_start\": 0.0, \"grading_end\": 0.07},"
             " \"material\": {\"density\": 2300, \"youngs_modulus\": %g, \"poissons_ratio\": %g},"
             " \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"cavity_wall\","
             "   \"value\": {\"times\": [0, 5e-4], \"values\": [0, %g]}},"
             "  {\"type\": \"fixed\", \"surface\": \"box_xmin\", \"components\": [\"x\"]},"
             "  {\"type\": \"fixed\", \"surface\": \"box_ymin\", \"components\": [\"y\"]},"
             "  {\"type\": \"fixed\", \"surface\": \"box_zmin\", \"components\": [\"z\"]},"
             "  {\"type\": \"fixed\", \"surface\": \"box_zmax\", \"components\": [\"z\"]}],"
             " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000},"
             " \"run\": {\"end_time\": 2.5e-3}}",
             a, near, E, nu, p);
  world w;
  fdem_error err = {0};
  CHECK(make_world(&w, text), "world");
  fdem_sim *sim = w.sim;
  const fdem_model *m = &w.model;
  *tets = (double)m->n_tets;
  const char *surf[] = {"cavity"};
  double v0 = fdem_sim_cavity_volume(sim, surf, 1);
  CHECK(fdem_sim_run(sim, NULL, &err) == FDEM_OK, "run: %s", err.message);
  double result;
  if (sphere) {
    result = fdem_sim_cavity_volume(sim, surf, 1) / v0 - 1;
  } else {
    int sid = fdem_model_find_surface(m, "cavity_wall");
    double sum = 0;
    int count = 0;
    for (int64_t f = m->surface_offset[sid]; f < m->surface_offset[sid + 1]; f++)
      for (int k = 0; k < 3; k++) {
        int64_t n = m->faces[f].node[k];
        double r0 = hypot(m->x0[n], m->y0[n]);
        sum += (sim->x[n] * m->x0[n] + sim->y[n] * m->y0[n]) / r0 - r0; /* radial displacement */
        count++;
      }
    result = sum / count;
  }
  fdem_status_report r;
  fdem_sim_report(sim, &r);
  printf("%s near %.4g m: %.0f tets, %lld steps, %.2f s, energy balance error %.2e\n", shape, near, *tets,
         (long long)r.step, r.wall_seconds, r.energy.balance_error);
  CHECK(r.energy.balance_error < 0.02, "%s: energy balance error %.3g", shape, r.energy.balance_error);
  free_world(&w);
  return result;
}

/* Limit of f(N) = f_inf - C N^-q through three (tet count, value) points. */
static double extrapolate(const double N[3], const double f[3], double *order)
{
  double lo = 0.05, hi = 4, q = 1;
  for (int it = 0; it < 200; it++) {
    q = 0.5 * (lo + hi);
    double a0 = pow(N[0], -q), a1 = pow(N[1], -q), a2 = pow(N[2], -q);
    double g = (f[1] - f[0]) / (f[2] - f[1]) - (a0 - a1) / (a1 - a2);
    double al0 = pow(N[0], -lo), al1 = pow(N[1], -lo), al2 = pow(N[2], -lo);
    double gl = (f[1] - f[0]) / (f[2] - f[1]) - (al0 - al1) / (al1 - al2);
    if (gl * g <= 0) hi = q;
    else lo = q;
  }
  *order = 3 * q; /* in terms of h ~ N^(-1/3) */
  double C = (f[1] - f[0]) / (pow(N[0], -q) - pow(N[1], -q));
  return f[2] + C * pow(N[2], -q);
}

int main(void)
{
  double G = E / (2 * (1 + nu));
  double u_sphere = p * a * ((1 + nu) * b * b * b + 2 * (1 - 2 * nu) * a * a * a) / (2 * E * (b * b * b - a * a * a));
  double dv_exact = 3 * u_sphere / a; /* ~ 3p/(4G) */
  double u_cyl = p * a * (1 + nu) * (b * b + (1 - 2 * nu) * a * a) / (E * (b * b - a * a)); /* ~ p a / (2G) */
  printf("closed forms: sphere dV/V = %.6g (infinite medium %.6g), cylinder u(a) = %.6g m (infinite %.6g)\n",
         dv_exact, 3 * p / (4 * G), u_cyl, p * a / (2 * G));
  /* Linear tetrahedra are too stiff: the cavity opens less than the closed
   * form at every resolution, and less so as the mesh is refined. */
  const double h[3] = {0.004, 0.002, 0.001};
  for (int c = 0; c < 2; c++) {
    const char *shape = c == 0 ? "sphere" : "cylinder";
    double exact = c == 0 ? dv_exact : u_cyl, N[3], val[3], err[3];
    for (int i = 0; i < 3; i++) {
      val[i] = run_case(shape, h[i], &N[i]);
      err[i] = val[i] / exact - 1;
      printf("  %s h = %.4g m (a/h = %.1f): %s = %.6g, error %+.2f%%\n", shape, h[i], a / h[i],
             c == 0 ? "dV/V" : "u(a)", val[i], 100 * err[i]);
      CHECK(err[i] < 0, "%s: the mesh is softer than the continuum (error %+.3g%%)", shape, 100 * err[i]);
      if (i) CHECK(fabs(err[i]) < fabs(err[i - 1]), "%s error must decrease: %.3g -> %.3g", shape, err[i - 1], err[i]);
    }
    double order, lim = extrapolate(N, val, &order);
    printf("  %s extrapolated to h -> 0: %.6g, error %+.2f%%, observed order %.2f in h\n", shape, lim,
           100 * (lim / exact - 1), order);
    CHECK(fabs(err[2]) < 0.02, "%s error at a/h = 10: %.3g%% (expected < 2%%)", shape, 100 * err[2]);
    CHECK(fabs(lim / exact - 1) < 0.015, "%s extrapolated error %.3g%% (expected < 1.5%%)", shape, 100 * (lim / exact - 1));
  }
  return test_finish("test_cavity_static");
}
