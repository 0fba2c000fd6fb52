/* The fluid coupling.
 *
 * A continuum sphere cavity (no fracture), injected at a rate ramped in and
 * then held until static (--rate and --fine: slow tests, 10 times slower
 * still under the sanitizers, which the quick part's runs cover):
 *  - the injected mass is the integral of rho0 Q (closed form);
 *  - energy is conserved with the fluid inside the balance, and the work
 *    the pressure loads do on the rock's nodes (the node pass, external
 *    work when the fluid is the only load) equals the fluid's own integral
 *    of P dV (the volume of the closed wetted surface): a pressure force
 *    that is not P dV/dx, or a volume that is not closed, breaks both;
 *  - the pressure rises with dP/d(ln m) = K Kc / (K + Kc), Kc = 4G/3 for a
 *    sphere in an infinite body, within the mesh error that
 *    test_cavity_static measures (--rate: 8% at a/h = 2.5; --fine: 2.2 mm
 *    at the wall, a/h = 4.5, 3%).
 * A stiff fluid (K = 1e11 and 1e12 Pa) driving fractures that it then fills
 * either runs with a bounded energy balance or stops with the error that
 * names the fluid's stiffness: never NaN, never a silent blow-up; a cavity
 * turned inside out stops with an error (both quick).
 * The closed surface's volume and gradient, computed in parallel a chunk of
 * pieces at a time, are the same bits on 1 and 2 threads, and over a
 * surface of several chunks equal the divergence theorem summed directly
 * over the cavity's triangles (quick).
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_scenes.h"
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

/* A cracking sphere cavity filled with a fluid of bulk modulus K. */
static void stiff_fluid(double K)
{
  char extra[512];
  snprintf(extra, sizeof extra,
           ", \"fluid\": {\"bulk_modulus\": %g, \"reference_density\": 1000, \"wetted_surfaces\": [\"cavity\"],"
           " \"injection\": {\"type\": \"rate\", \"rate\": 1e-4}}", K);
  world w;
  memset(&w, 0, sizeof w);
  fdem_error err = {0};
  CHECK(test_scene_cavity(&w.scene, "sphere", 0.012, 0.04, "{\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.03}", extra) == FDEM_OK, "stiff scene");
  w.scene.run.end_time = 6e-4;
  w.scene.run.safety_factor = 1.0;
  CHECK(fdem_mesh_for_scene(&w.scene, &w.mesh, &err) == FDEM_OK && fdem_model_build(&w.mesh, &w.scene, &w.model, &err) == FDEM_OK &&
            fdem_sim_create(&w.scene, &w.model, &w.sim, &err) == FDEM_OK,
        "stiff world: %s", err.message);
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  double worst = 0;
  fdem_status st = FDEM_OK;
  while (st == FDEM_OK && !fdem_sim_done(s)) {
    st = fdem_sim_advance(s, 20, NULL, &err);
    worst = fmax(worst, s->energy.balance_error);
    CHECK(isfinite(s->fluid.pressure) && isfinite(s->fluid.volume), "K = %g: pressure %g, volume %g", K, s->fluid.pressure,
          s->fluid.volume);
  }
  printf("K = %.0e Pa: %s at t = %.4g ms, dt %.3g s (%s), %lld broken, %lld wet, P %.4g MPa, balance error <= %.2g%s%s\n",
         K, st == FDEM_OK ? "ran" : "stopped", 1e3 * s->time, s->dt, fdem_dt_limit_name(s->dt_limit),
         (long long)s->n_events, (long long)s->fluid.n_wet, s->fluid.pressure / 1e6, worst, st ? ": " : "",
         st ? err.message : "");
  if (st == FDEM_OK) {
    CHECK(s->fluid.n_wet > 0, "K = %g: the cracks are wet", K);
    CHECK(worst < 1e-2, "K = %g: energy balance error %.3g", K, worst);
  } else {
    CHECK(st == FDEM_ERR_NUMERICAL && strstr(err.message, "fluid") != NULL, "K = %g: unclear stop: %s", K, err.message);
  }
  free_world(&w);
}

/* A cavity turned inside out (its wall's nodes mirrored through the centre)
 * holds a negative volume: a numerical failure that says so, not a pressure
 * silently held at P0. */
static void inverted_cavity(fdem_sim *s)
{
  fdem_error err = {0};
  for (int64_t i = 0; i < s->fluid.n_slots; i++) {
    int64_t n = s->fluid.slot_node[i];
    s->x[n] = -s->x[n], s->y[n] = -s->y[n], s->z[n] = -s->z[n];
  }
  fdem_status inside_out = fluid_loads(s, s->time, &err);
  CHECK(inside_out == FDEM_ERR_NUMERICAL && strstr(err.message, "wetted volume is -"), "inverted cavity: %s", err.message);
}

/* Injection at a rate ramped in over 1 ms, then held until static, on a mesh
 * of size h at the wall; the pressure rise within tol of the closed form. */
static void rate_injection(double h, double tol)
{
  char json[4096];
  const double K = 2.2e9, rho0 = 1000, E = 10e9, nu = 0.27, G = E / (2 * (1 + nu));
  snprintf(json, sizeof json, SCENE_FMT, h,
           "{\"type\": \"rate\", \"rate\": {\"times\": [0, 1e-3, 1.0001e-3], \"values\": [4e-9, 4e-9, 0]}}");
  world w;
  CHECK(make_world(&w, json), "rate world");
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  double m0 = s->fluid.mass, worst = 0;
  fdem_error err = {0};
  while (!fdem_sim_done(s)) {
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    worst = fmax(worst, s->energy.balance_error);
  }
  double lnm = log(s->fluid.mass / m0), P_rate = s->fluid.pressure;
  /* The rate falls to zero over 0.1 us, sampled at step midpoints: 1e-4. */
  CHECK_REL(s->fluid.mass - m0, rho0 * 4e-9 * 1e-3, 1e-4, "injected mass");
  const fdem_energy *e = &s->energy;
  printf("energy: injected %.6g J, pressure work %.6g J, work at the nodes less it %.3g J, fluid stores %.4g J, "
         "balance error <= %.2g\n", e->injected, e->pressure_work, e->external_work, e->fluid, worst);
  /* Both works are trapezoid sums of the same motion: they differ at second
   * order in dt; measured 2.6e-7 relative. */
  CHECK(fabs(e->external_work) < 1e-5 * e->pressure_work, "pressure work at the nodes and P dV differ by %.3g J of %.3g J",
        e->external_work, e->pressure_work);
  CHECK(worst < 1e-4, "energy balance error %.3g with the fluid inside", worst);
  inverted_cavity(s);
  free_world(&w);

  double slope = P_rate / lnm, Kc = 4 * G / 3, want = K * Kc / (K + Kc);
  printf("pressure rise: dP/dln(m) = %.5g Pa; closed form K Kc/(K+Kc) with Kc = 4G/3 = %.5g Pa: %.5g Pa (%+.2f%%)\n",
         slope, Kc, want, 100 * (slope / want - 1));
  CHECK(fabs(slope / want - 1) < tol, "dP/d(ln m) %.4g vs closed form %.4g: more than %g%% at a/h = %.3g", slope, want,
        100 * tol, 0.01 / h);
}

/* No argument: the stiff fluids and the inverted cavity (quick, so that the
 * sanitizer build runs the fluid's code); --rate: the rate injection on the
 * 4 mm mesh (8%); --fine: on the 2.2 mm mesh (3%). */
/* A finely meshed sphere cavity (about 1,700 faces: over 3,000 pieces,
 * several chunks), its nodes moved pseudo-randomly: the volume and every
 * node's dV/dx on 1 and 2 threads bit for bit, and the volume against the
 * plain sum of det(a, b, c) / 6 over the cavity's triangles (one copy per
 * mesh node in the continuum: the closing pieces add nothing). */
static void surface_threads(void)
{
#ifdef _OPENMP
  const char *json =
      "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.06, 0.06, 0.06],"
      "  \"cavity\": {\"shape\": \"sphere\", \"radius\": 0.01}},"
      " \"mesh\": {\"size_near\": 0.0013, \"size_far\": 0.012, \"grading_start\": 0.001, \"grading_end\": 0.02},"
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27},"
      " \"fluid\": {\"bulk_modulus\": 2.2e9, \"reference_density\": 1000, \"wetted_surfaces\": [\"cavity\"],"
      "   \"injection\": {\"type\": \"rate\", \"rate\": 4e-9}}, \"run\": {\"end_time\": 1e-4}}";
  world w;
  CHECK(make_world(&w, json), "fine cavity world");
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  const fdem_model *m = s->model;
  uint64_t r = 88172645463325252ull;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    double *x[3] = {&s->x[n], &s->y[n], &s->z[n]};
    for (int d = 0; d < 3; d++) {
      r ^= r << 13, r ^= r >> 7, r ^= r << 17;
      *x[d] += 2e-5 * ((double)(r >> 11) / 9007199254740992.0 - 0.5);
    }
  }
  fluid_state *f = &s->fluid;
  size_t bytes = (size_t)(3 * f->n_slots) * sizeof(double);
  double V[2], *g[2] = {malloc(bytes), malloc(bytes)};
  for (int th = 1; th <= 2; th++) {
    omp_set_num_threads(th);
    V[th - 1] = fluid_surface_volume(s);
    memcpy(g[th - 1], f->slot_grad, bytes);
  }
  omp_set_num_threads(2);
  CHECK(2 * f->n_cavity_faces > 2 * 1024, "%lld cavity faces: fewer pieces than two chunks", (long long)f->n_cavity_faces);
  CHECK(!memcmp(&V[0], &V[1], sizeof(double)), "volume on 1 and 2 threads: %.17g vs %.17g", V[0], V[1]);
  CHECK(!memcmp(g[0], g[1], bytes), "dV/dx differs between 1 and 2 threads");
  double direct = 0;
  for (int64_t i = 0; i < f->n_cavity_faces; i++) { /* the faces point into the cavity: reversed */
    const int64_t *nd = m->faces[f->cavity_face[i]].node;
    double a[3] = {s->x[nd[0]], s->y[nd[0]], s->z[nd[0]]}, b[3] = {s->x[nd[2]], s->y[nd[2]], s->z[nd[2]]},
           c[3] = {s->x[nd[1]], s->y[nd[1]], s->z[nd[1]]};
    direct += (a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
  }
  CHECK(fabs(V[0] - direct) < 1e-12 * direct, "volume %.15g against the divergence theorem's %.15g", V[0], direct);
  printf("closed surface: %lld cavity faces, V = %.9g m^3 (sphere 4.18879e-06), same bits on 1 and 2 threads\n",
         (long long)f->n_cavity_faces, V[0]);
  free(g[0]);
  free(g[1]);
  free_world(&w);
#endif
}


/* The wetted surfaces are a union that must close the cavity: "cavity" and
 * its part "cavity_wall" listed together hold the volume "cavity" alone
 * holds (each face once), and the wall without its ends is refused. */
static void wetted_union(void)
{
#define WETTED_FMT \
      "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.2, 0.2, 0.2]," \
      "  \"cavity\": {\"shape\": \"cylinder\", \"radius\": 0.01, \"length\": 0.04, \"axis\": [0, 0, 1]}}," \
      " \"mesh\": {\"size_near\": 0.008, \"size_far\": 0.04, \"grading_start\": 0.01, \"grading_end\": 0.07}," \
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27}," \
      " \"fluid\": {\"bulk_modulus\": 2.2e9, \"reference_density\": 1000, \"wetted_surfaces\": [%s]," \
      "   \"injection\": {\"type\": \"rate\", \"rate\": 1e-6}}, \"run\": {\"end_time\": 1e-3} %s}"
  char json[2048];
  double volume[2] = {0, 0};
  const char *lists[2] = {"\"cavity\"", "\"cavity\", \"cavity_wall\""};
  for (int k = 0; k < 2; k++) {
    snprintf(json, sizeof json, WETTED_FMT, lists[k], "");
    world w;
    CHECK(make_world(&w, json), "wetted %s", lists[k]);
    if (w.sim) volume[k] = w.sim->fluid.volume;
    free_world(&w);
  }
  CHECK(volume[0] > 0 && volume[1] == volume[0], "a face listed twice is one: %.9g against %.9g m^3", volume[1], volume[0]);
  /* The cylinder's own volume, within its faceting (8 mm faces on a 10 mm radius: about 7% less). */
  CHECK_REL(volume[0], M_PI * 0.01 * 0.01 * 0.04, 0.15, "the cavity's volume");
  /* A pressure where the fluid presses already would load the wall twice. */
  snprintf(json, sizeof json, WETTED_FMT, "\"cavity\"",
           ", \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"cavity_wall\", \"value\": 1e6}]");
  world twice;
  memset(&twice, 0, sizeof twice);
  fdem_diagnostics d2 = {0};
  fdem_error e2 = {0};
  CHECK(fdem_scene_load(&twice.scene, json, strlen(json), NULL, NULL, &d2) == FDEM_OK &&
            fdem_mesh_for_scene(&twice.scene, &twice.mesh, &e2) == FDEM_OK &&
            fdem_model_build(&twice.mesh, &twice.scene, &twice.model, &e2) == FDEM_OK &&
            fdem_sim_create(&twice.scene, &twice.model, &twice.sim, &e2) == FDEM_ERR_INVALID_SCENE &&
            strstr(e2.message, "/boundary_conditions/0/surface: the fluid presses on \"cavity_wall\" already"),
        "a pressure on a wetted surface is refused: %s", e2.message);
  free_world(&twice);
  fdem_diagnostics_free(&d2);
  snprintf(json, sizeof json, WETTED_FMT, "\"cavity_wall\"", "");
  fdem_diagnostics d = {0};
  fdem_error err = {0};
  world w;
  memset(&w, 0, sizeof w);
  CHECK(fdem_scene_load(&w.scene, json, strlen(json), NULL, NULL, &d) == FDEM_OK &&
            fdem_mesh_for_scene(&w.scene, &w.mesh, &err) == FDEM_OK &&
            fdem_model_build(&w.mesh, &w.scene, &w.model, &err) == FDEM_OK,
        "open wetted surface: the model");
  CHECK(fdem_sim_create(&w.scene, &w.model, &w.sim, &err) == FDEM_ERR_INVALID_SCENE &&
            strstr(err.message, "/fluid/wetted_surfaces: the wetted surfaces do not close the cavity"),
        "the wall without its ends is refused: %s", err.message);
  free_world(&w);
  fdem_diagnostics_free(&d);
}

int main(int argc, char **argv)
{
  const char *mode = argc > 1 ? argv[1] : "";
  if (!strcmp(mode, "--rate")) {
    rate_injection(0.004, 0.08);
  } else if (!strcmp(mode, "--fine")) {
    rate_injection(0.0022, 0.03);
  } else {
    surface_threads();
    wetted_union();
    stiff_fluid(1e11);
    stiff_fluid(1e12);
    char json[4096];
    snprintf(json, sizeof json, SCENE_FMT, 0.008, "{\"type\": \"rate\", \"rate\": 4e-9}");
    world w;
    CHECK(make_world(&w, json), "cavity world");
    fdem_error err = {0};
    if (w.sim) {
      CHECK(fdem_sim_advance(w.sim, 50, NULL, &err) == FDEM_OK, "50 steps: %s", err.message);
      inverted_cavity(w.sim);
      free_world(&w);
    }
  }
  return test_finish("test_fluid");
}
