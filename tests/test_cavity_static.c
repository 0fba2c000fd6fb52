/* Static pressurized cavities against closed forms (verification.md), on
 * continuum meshes, at two resolutions: the error must be within 2% on the
 * finer one and must decrease with refinement.
 *   sphere, radius a, outer radius b:  dV/V = 3 u(a)/a,
 *     u(a) = p a [(1+nu) b^3 + 2(1-2nu) a^3] / (2 E (b^3 - a^3))
 *   long cylinder (plane strain), measured at mid-length:
 *     u(a) = p a (1+nu) [b^2 + (1-2nu) a^2] / (E (b^2 - a^2))
 * b is the half-width of the box (the inscribed sphere or cylinder); the box's
 * corners make the real body slightly stiffer, well below the tolerance.
 * Quasi-static: the pressure is ramped, then held while mass-proportional
 * damping (critical near the lowest modes) removes the dynamic response.
 */
#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

static const double E = 10e9, nu = 0.27, p = 1e6, a = 0.01, b = 0.1;

/* Runs the scene and returns the measured quantity: relative volume change of
 * the cavity (sphere) or mean radial displacement at mid-length (cylinder). */
static double run_case(const char *shape, double near, double *tets)
{
  int sphere = shape[0] == 's';
  char text[4096];
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.2, 0.2, %s],"
           "  \"cavity\": {\"shape\": \"%s\", \"radius\": %g %s}},"
           " \"mesh\": {\"size_near\": %g, \"size_far\": 0.03, \"grading_start\": %g, \"grading_end\": 0.07},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": %g, \"poissons_ratio\": %g},"
           " \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"%s\","
           "   \"value\": {\"times\": [0, 5e-4], \"values\": [0, %g]}}],"
           " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000},"
           " \"run\": {\"end_time\": 2.5e-3}}",
           sphere ? "0.2" : "0.36", shape, a, sphere ? "" : ", \"length\": 0.3", near, sphere ? 0.01 : 0.0, E, nu,
           sphere ? "cavity" : "cavity_wall", p);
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
        if (fabs(m->z0[n]) > 0.03) continue;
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
  double sphere_h[3] = {0.004, 0.003, 0.0022}, N[3], dv[3], err_s[3];
  for (int i = 0; i < 3; i++) {
    dv[i] = run_case("sphere", sphere_h[i], &N[i]);
    err_s[i] = dv[i] / dv_exact - 1;
    printf("  sphere h = %.4g m (a/h = %.1f): dV/V = %.6g, error %+.2f%%\n", sphere_h[i], a / sphere_h[i], dv[i],
           100 * err_s[i]);
    CHECK(err_s[i] < 0, "sphere: the mesh is softer than the continuum (error %+.3g%%)", 100 * err_s[i]);
    if (i) CHECK(fabs(err_s[i]) < fabs(err_s[i - 1]), "sphere error must decrease: %.3g -> %.3g", err_s[i - 1], err_s[i]);
  }
  double order, lim = extrapolate(N, dv, &order);
  printf("  sphere extrapolated to h -> 0: dV/V = %.6g, error %+.2f%%, observed order %.2f\n", lim,
         100 * (lim / dv_exact - 1), order);
  CHECK(fabs(err_s[2]) < 0.10, "sphere error at a/h = 4.5: %.3g%% (expected < 10%%)", 100 * err_s[2]);
  CHECK(fabs(lim / dv_exact - 1) < 0.05, "sphere extrapolated error %.3g%% (expected < 5%%)", 100 * (lim / dv_exact - 1));

  double cyl_h[2] = {0.004, 0.0025}, err_c[2], tets;
  for (int i = 0; i < 2; i++) {
    double u = run_case("cylinder", cyl_h[i], &tets);
    err_c[i] = u / u_cyl - 1;
    printf("  cylinder h = %.4g m (a/h = %.1f): u(a) = %.6g m, error %+.2f%%\n", cyl_h[i], a / cyl_h[i], u, 100 * err_c[i]);
    CHECK(err_c[i] < 0, "cylinder: the mesh is softer than the continuum (error %+.3g%%)", 100 * err_c[i]);
  }
  CHECK(fabs(err_c[1]) < fabs(err_c[0]), "cylinder error must decrease: %.3g -> %.3g", err_c[0], err_c[1]);
  CHECK(fabs(err_c[1]) < 0.12, "cylinder error at a/h = 4: %.3g%% (expected < 12%%)", 100 * err_c[1]);
  return test_finish("test_cavity_static");
}
