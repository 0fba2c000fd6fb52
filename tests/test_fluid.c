/* The fluid coupling on a continuum sphere cavity (no fracture):
 *  - bookkeeping: rho0 V exp((P - P0)/K) equals the injected mass at every
 *    step (seed eq. 1 inverted; round-off);
 *  - the pressure rises with dP/d(ln m) = K K_c / (K + K_c), where K_c is the
 *    cavity stiffness dP/d(ln V) of the same mesh, measured by a second run
 *    with a prescribed pressure (1%); the deviation of K_c from 4G/3 (the
 *    mesh error, see test_cavity_static) is reported. With --fine (a slow
 *    test) the mesh is 2.2 mm at the wall (a/h = 4.5), where the rise is
 *    within 3% of the closed form K Kc/(K + Kc), Kc = 4G/3. */
#include <string.h>

#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

#define SCENE_FMT \
    "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.2, 0.2, 0.2]," \
    "  \"cavity\": {\"shape\": \"sphere\", \"radius\": 0.01}}," \
    " \"mesh\": {\"size_near\": %g, \"size_far\": 0.03, \"grading_start\": 0.01, \"grading_end\": 0.07}," \
    " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27}," \
    " \"fluid\": {\"bulk_modulus\": 2.2e9, \"reference_density\": 1000, \"wetted_surfaces\": [\"cavity\"]," \
    "   \"injection\": %s}," \
    " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000}," \
    " \"run\": {\"end_time\": 2.5e-3}}"

int main(int argc, char **argv)
{
  const int fine = argc > 1 && !strcmp(argv[1], "--fine");
  const double h = fine ? 0.0022 : 0.004;
  char json[4096];
  const double K = 2.2e9, rho0 = 1000, E = 10e9, nu = 0.27, G = E / (2 * (1 + nu));
  /* 1. Injection at a rate ramped in over 1 ms, then held until static. */
  snprintf(json, sizeof json, SCENE_FMT, h,
           "{\"type\": \"rate\", \"rate\": {\"times\": [0, 1e-3, 1.0001e-3], \"values\": [4e-9, 4e-9, 0]}}");
  world w;
  CHECK(make_world(&w, json), "rate world");
  fdem_sim *s = w.sim;
  double worst = 0, m0 = s->fluid.mass, V0 = s->fluid.volume;
  fdem_error err = {0};
  while (!fdem_sim_done(s)) {
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    double implied = rho0 * s->fluid.volume * exp(s->fluid.pressure / K);
    worst = fmax(worst, fabs(implied / s->fluid.mass - 1));
  }
  CHECK(worst < 1e-12, "mass bookkeeping off by %.3g (relative)", worst);
  double lnm = log(s->fluid.mass / m0), P_rate = s->fluid.pressure, lnV_rate = log(s->fluid.volume / V0);
  /* The rate falls to zero over 0.1 us, sampled at step midpoints: 1e-4. */
  CHECK_REL(s->fluid.mass - m0, rho0 * 4e-9 * 1e-3, 1e-4, "injected mass");
  free_world(&w);

  /* 2. The same pressure prescribed: the mesh's own cavity stiffness. */
  char inj[256];
  snprintf(inj, sizeof inj, "{\"type\": \"pressure\", \"pressure\": {\"times\": [0, 1e-3], \"values\": [0, %.17g]}}", P_rate);
  snprintf(json, sizeof json, SCENE_FMT, h, inj);
  CHECK(make_world(&w, json), "pressure world");
  CHECK(fdem_sim_run(w.sim, NULL, &err) == FDEM_OK, "run: %s", err.message);
  double Kc = P_rate / log(w.sim->fluid.volume / w.sim->fluid.volume0);
  free_world(&w);

  double slope = P_rate / lnm, want = K * Kc / (K + Kc);
  double Kc_exact = 4 * G / 3, want_exact = K * Kc_exact / (K + Kc_exact);
  printf("pressure rise: dP/dln(m) = %.5g Pa; K Kc/(K+Kc) = %.5g Pa with the mesh's Kc = %.5g Pa (%+.2f%%);\n"
         "  against 4G/3 = %.5g Pa: %.5g Pa (%+.2f%%); cavity dV/V %.4g\n",
         slope, want, Kc, 100 * (slope / want - 1), Kc_exact, want_exact, 100 * (slope / want_exact - 1), lnV_rate);
  CHECK_REL(slope, want, 0.01, "dP/d(ln m) against the mesh's cavity stiffness");
  if (fine)
    CHECK(fabs(slope / want_exact - 1) < 0.03, "dP/d(ln m) %.4g vs closed form %.4g: more than 3%% at a/h = 4.5", slope,
          want_exact);
  else
    CHECK(fabs(slope / want_exact - 1) < 0.08, "dP/d(ln m) %.4g vs closed form %.4g: beyond the mesh error", slope,
          want_exact);
  return test_finish("test_fluid");
}
