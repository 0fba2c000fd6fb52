/* Dynamics: a P-wave in a laterally confined bar arrives at x / c_p (2%), the
 * same with adaptive insertion's dormant faces, and an undamped body keeps its
 * energy after a load pulse (0.1%). --compliance: the bar with crack elements
 * on every face, slower by the elements' compliance. */
#include <string.h>

#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

/* Rollers on the four long sides make the bar uniaxial-strain: the front
 * travels at c_p = sqrt((lambda + 2 mu) / rho) exactly in the continuum. */
#define BAR                                                                                          \
  "{\"geometry\": {\"type\": \"box\", \"size\": [0.4, 0.02, 0.02]}, \"mesh\": {\"size_far\": 0.004}," \
  " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27 %s}, %s"     \
  " \"boundary_conditions\": [%s"                                                                    \
  "  {\"type\": \"fixed\", \"surface\": \"box_ymin\", \"components\": [\"y\"]},"                     \
  "  {\"type\": \"fixed\", \"surface\": \"box_ymax\", \"components\": [\"y\"]},"                     \
  "  {\"type\": \"fixed\", \"surface\": \"box_zmin\", \"components\": [\"z\"]},"                     \
  "  {\"type\": \"fixed\", \"surface\": \"box_zmax\", \"components\": [\"z\"]}],"                    \
  " \"run\": {\"end_time\": %g, \"safety_factor\": 0.5}}"

static double section_velocity(const fdem_sim *s, double x, double half)
{
  double sum = 0;
  int n = 0;
  for (int64_t i = 0; i < s->n_nodes; i++)
    if (fabs(s->model->x0[i] - x) < half) sum += s->vx[i], n++;
  return n ? sum / n : 0;
}

/* Crack-element material and region, for the compliance measurement. */
#define CRACKS_MATERIAL                                                                                   \
  ", \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"                   \
  " \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"        \
  " \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9"
#define CRACKS_REGION "\"breakable\": {\"type\": \"all\"},"
#define ADAPTIVE_REGION "\"breakable\": {\"type\": \"all\", \"insertion\": \"adaptive\"},"

/* Front speed of a velocity step in the confined bar: cracks 0 without
 * crack elements, 1 with one on every face, 2 with adaptive insertion (the
 * wave's stress, 0.1 f_t, inserts none). */
static double wave_speed(int cracks, double *cp_out)
{
  const double E = 10e9, nu = 0.27, rho = 2300, v0 = 0.01, ramp = 2e-6;
  double cp = sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) / rho);
  char json[4096], bc[256];
  snprintf(bc, sizeof bc,
           "{\"type\": \"velocity\", \"surface\": \"box_xmin\", \"component\": \"x\","
           " \"value\": {\"times\": [0, %g], \"values\": [0, %g]}},", ramp, v0);
  snprintf(json, sizeof json, BAR, cracks ? CRACKS_MATERIAL : "", cracks == 2 ? ADAPTIVE_REGION : cracks ? CRACKS_REGION : "", bc,
           1.8e-4); /* the reflection reaches x = 0.1 at 2.1e-4 s */
  *cp_out = cp;
  world w;
  CHECK(make_world(&w, json), "bar");
  if (!w.sim) return 0;
  fdem_sim *s = w.sim;
  /* Front = where the section velocity crosses v0/2, measured at two stations
   * so that the start-up of the ramp cancels. */
  double xa = -0.1, xb = 0.1, ta = -1, tb = -1;
  fdem_error err = {0};
  while (!fdem_sim_done(s) && tb < 0) {
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    if (ta < 0 && section_velocity(s, xa, 0.004) >= v0 / 2) ta = s->time;
    if (tb < 0 && section_velocity(s, xb, 0.004) >= v0 / 2) tb = s->time;
  }
  double c = (xb - xa) / (tb - ta);
  CHECK(ta > 0 && tb > 0, "the wave arrived");
  CHECK(s->n_events == 0, "the wave broke %lld crack elements", (long long)s->n_events);
  free_world(&w);
  return c;
}

/* The continuum's front, and adaptive insertion's on the same bar. */
static void test_p_wave(void)
{
  double cp, c = wave_speed(0, &cp);
  printf("P-wave: %.1f m/s measured between x = -0.10 and 0.10 m, c_p = %.1f m/s (%.2f%%)\n", c, cp, 100 * (c / cp - 1));
  CHECK_REL(c, cp, 0.02, "P-wave speed");
  /* Adaptive insertion: the same breakable bar without the compliance that
   * crack elements on every face bring (test_wave --compliance). The model
   * is still split, its copies moving in groups: the front must cross the
   * stations on the same steps as in the plain continuum. */
  double ca = wave_speed(2, &cp);
  printf("P-wave with adaptive insertion (no element inserted): %.1f m/s (%+.3f%% from the continuum run's %.1f m/s)\n",
         ca, 100 * (ca / c - 1), c);
  /* Within the timing of the front: the adaptive run's step is sized for
   * every element it may insert (smaller than the continuum's), and a
   * crossing is known to a step, 1.1e-7 of the 8.7e-5 s between the
   * stations: two steps are 0.26%. */
  CHECK_REL(ca, c, 0.003, "adaptive insertion's P-wave speed against the continuum's");
}

/* Artificial compliance of intrinsic crack elements: springs p_f / h per
 * area in series with the elements. In 1D with one crack per element length
 * h, M_eff / M = 1 / (1 + M / p_f); on an unstructured mesh the number of
 * faces a wave crosses per h is a mesh constant kappa, so
 * (c / c_eff)^2 = 1 + kappa M / p_f. Measured here and reported. */
static void test_compliance(void)
{
  double cp, c = wave_speed(0, &cp), cc = wave_speed(1, &cp);
  double M = 10e9 * 0.73 / (1.27 * 0.46), kappa = ((cp / cc) * (cp / cc) - 1) * 100e9 / M;
  printf("P-wave with crack elements on every face: %.1f m/s, %.2f%% below the continuum's %.1f m/s; "
         "(c/c_eff)^2 - 1 = kappa M/p_f with kappa = %.2f (1D layering: kappa = 1)\n", cc, 100 * (1 - cc / c), c, kappa);
  /* What adaptive insertion removes (test_p_wave: its front is the continuum's). */
  CHECK(cc * 1.1 < c, "crack elements on every face slow the wave by more than 10%% (%.1f against %.1f m/s)", cc, c);
  /* Measured 3.74 on this 4 mm mesh (docs/formulation.md): faces of a tet mesh lie at all angles
   * and a wave crosses several per edge length, so the 1D estimate is low by that factor. */
  CHECK(kappa > 2 && kappa < 6, "compliance factor kappa = %.3g outside [2, 6]", kappa);
}

static void test_energy_conservation(void)
{
  /* A compressive traction pulse on one end, then free vibration, undamped. */
  char json[4096];
  snprintf(json, sizeof json, BAR, "", "",
           "{\"type\": \"traction\", \"surface\": \"box_xmin\", \"value\": "
           "[{\"times\": [0, 5e-6, 1e-5], \"values\": [0, 1e6, 0]}, 0, 0]},", 3e-4);
  world w;
  CHECK(make_world(&w, json), "bar");
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  fdem_error err = {0};
  double worst = 0, work_end = 0, work_later = 0;
  while (!fdem_sim_done(s)) {
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    if (s->time > 1.2e-5) {
      if (work_end == 0) work_end = s->energy.external_work;
      worst = fmax(worst, s->energy.balance_error);
      work_later = s->energy.external_work;
    }
  }
  printf("undamped bar: work in %.6g J, worst balance error after the pulse %.3g, kinetic %.3g J, strain %.3g J\n",
         work_end, worst, s->energy.kinetic, s->energy.strain);
  CHECK(work_end > 0, "the pulse did work");
  CHECK(fabs(work_later - work_end) <= 1e-12 * work_end, "no work after the pulse");
  CHECK(worst < 1e-3, "energy not conserved: balance error %.3g > 0.1%%", worst);
  CHECK(s->energy.damping == 0, "undamped run dissipates %.3g J", s->energy.damping);
  free_world(&w);
}

/* --compliance: the bar full of crack elements (a slow test, which the
 * sanitizer build leaves out). */
int main(int argc, char **argv)
{
  if (argc > 1 && !strcmp(argv[1], "--compliance")) {
    test_compliance();
    return test_finish("test_wave");
  }
  test_p_wave();
  test_energy_conservation();
  return test_finish("test_wave");
}
