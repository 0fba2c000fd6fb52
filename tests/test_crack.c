/* The cohesive law of crack elements on a single element between two tets:
 * the force-opening curve point by point, energy G x area to break in pure
 * Mode I and II (1%), the mixed-mode criterion, damage kept on unloading, and
 * the same broken set and bits on 1 and 2 threads. */
#ifdef _OPENMP
#include <omp.h>
#endif

#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

static const double f_t = 0.5e6, coh = 1e6, G_I = 0.1, G_II = 1.0, p_f = 100e9;

/* Two tets on either side of one triangle (edge ~1 cm). */
static int two_tets(world *w, double cohesion, double tan_phi_deg)
{
  char json[2048];
  snprintf(json, sizeof json,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.1, 0.1]}, \"mesh\": {\"size_far\": 0.05},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"
           "  \"tensile_strength\": %g, \"cohesion\": %g, \"mode_I_fracture_energy\": %g,"
           "  \"mode_II_fracture_energy\": %g, \"friction_angle_deg\": %g, \"normal_contact_penalty\": 200e9,"
           "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": %g},"
           " \"breakable\": {\"type\": \"all\"}, \"run\": {\"end_time\": 1}}",
           f_t, cohesion, G_I, G_II, tan_phi_deg, p_f);
  fdem_diagnostics d = {0};
  fdem_error err = {0};
  memset(w, 0, sizeof *w);
  if (fdem_scene_load(&w->scene, json, strlen(json), NULL, NULL, &d) != FDEM_OK) return 0;
  static double xyz[] = {0, 0, 0, 0.01, 0, 0, 0, 0.01, 0, 0.003, 0.003, 0.01, 0.003, 0.003, -0.01};
  static int64_t tets[] = {0, 1, 2, 3, 0, 2, 1, 4};
  static int32_t vol[] = {-1, -1};
  fdem_mesh mesh = {.n_nodes = 5, .xyz = xyz, .n_tets = 2, .tets = tets, .tet_volume = vol};
  int ok = fdem_model_build(&mesh, &w->scene, &w->model, &err) == FDEM_OK &&
           fdem_sim_create(&w->scene, &w->model, &w->sim, &err) == FDEM_OK;
  if (!ok) fprintf(stderr, "%s\n", err.message);
  fdem_diagnostics_free(&d);
  return ok && w->model.n_cracks == 1;
}

/* Moves side 1 (the tet on the normal's side) rigidly to separation `sep`,
 * with velocities that tell the element how far it moved. Returns the
 * element's force on side 1 (sum over its 3 nodes). */
static void separate(fdem_sim *s, const double sep[3], const double prev[3], double force[3])
{
  const fdem_crack_element *ce = &s->model->cracks[0];
  int64_t t1 = ce->tet[1];
  for (int k = 0; k < 4; k++) {
    int64_t n = s->model->tet[4 * t1 + k];
    s->x[n] = s->model->x0[n] + sep[0];
    s->y[n] = s->model->y0[n] + sep[1];
    s->z[n] = s->model->z0[n] + sep[2];
    s->vx[n] = (sep[0] - prev[0]) / s->dt;
    s->vy[n] = (sep[1] - prev[1]) / s->dt;
    s->vz[n] = (sep[2] - prev[2]) / s->dt;
  }
  s->step++;
  crack_forces(s);
  crack_collect_events(s);
  const double *slot = s->corner_force + 12 * s->n_tets;
  force[0] = force[1] = force[2] = 0;
  for (int k = 0; k < 3; k++)
    for (int d = 0; d < 3; d++) force[d] -= slot[3 * k + d]; /* side 1 takes side 0's slots negated */
}

static double z_of(double D)
{
  const double a = 0.63, b = 1.8, c = 6.0;
  return D >= 1 ? 0 : (1 - (a + b - 1) / (a + b) * exp(D * (a + c * b) / ((a + b) * (1 - a - b)))) * (a * (1 - D) + b * pow(1 - D, c));
}

/* Pure mode along direction dir (the normal for Mode I, in-plane for II). */
static void pure_mode(int normal, const char *label)
{
  world w;
  CHECK(two_tets(&w, coh, 30), "%s: two-tet world", label);
  fdem_sim *s = w.sim;
  const crack_params *cp = &s->crack_par[0];
  double A = s->crack_area0[0];
  /* The face lies in z = 0; the normal points from tet[0] into tet[1]. */
  int64_t apex = -1;
  for (int k = 0; k < 4; k++)
    if (w.model.z0[w.model.tet[4 * w.model.cracks[0].tet[1] + k]] != 0) apex = w.model.tet[4 * w.model.cracks[0].tet[1] + k];
  double n[3] = {0, 0, w.model.z0[apex] > 0 ? 1 : -1}, e[3] = {1, 0, 0};
  const double *dir = normal ? n : e;
  double f = normal ? f_t : coh, G = normal ? G_I : G_II;
  double peak = 2 * f / cp->k;
  double tail = (G - 2.0 / 3.0 * f * peak) / (s->softening_integral * f);
  double prev[3] = {0, 0, 0}, force[3], work = 0, last_f = 0, worst = 0;
  int steps = 20000;
  double top = peak + tail;
  for (int i = 1; i <= steps + 10; i++) {
    double o = top * i / steps, sep[3] = {o * dir[0], o * dir[1], o * dir[2]};
    separate(s, sep, prev, force);
    double fmag = -(force[0] * dir[0] + force[1] * dir[1] + force[2] * dir[2]); /* side 1 pulled back */
    double sigma = o <= peak ? (2 * o / peak - (o / peak) * (o / peak)) * f : z_of((o - peak) / tail) * f;
    worst = fmax(worst, fabs(fmag - A * sigma));
    work += 0.5 * (fmag + last_f) * (top / steps);
    last_f = fmag;
    memcpy(prev, sep, sizeof prev);
  }
  CHECK(worst < 1e-6 * A * f, "%s: force-opening curve off by %.3g N (peak %.3g N)", label, worst, A * f);
  CHECK(s->n_events == 1 && s->crack_state[0] == CRACK_BROKEN, "%s: the element broke", label);
  if (s->n_events == 1) {
    CHECK(s->events[0].mode == (normal ? FDEM_MODE_I : FDEM_MODE_II), "%s: mode %s", label,
          fdem_fracture_mode_name(s->events[0].mode));
    CHECK_REL(s->events[0].energy, G * A, 0.01, "event energy = G x area");
  }
  CHECK_REL(work, G * A, 0.01, "work of separation = G x area");
  CHECK_REL(crack_dissipated(s), G * A, 0.01, "dissipated (element bookkeeping) = G x area");
  printf("%s: work to break %.6g J, G A = %.6g J (%+.3f%%), element bookkeeping %.6g J\n", label, work, G * A,
         100 * (work / (G * A) - 1), crack_dissipated(s));
  free_world(&w);
}

/* Shear to failure under a held compression: the normal force carries on
 * unchanged through the break (the bond's compression penalty stays: the
 * hand-over to contact is continuous), and after it the shear force is
 * Coulomb friction, at most tan(phi) N and close to it while sliding. */
static void shear_break_under_compression(void)
{
  world w;
  CHECK(two_tets(&w, coh, 30), "compressed shear: two-tet world");
  fdem_sim *s = w.sim;
  const crack_params *cp = &s->crack_par[0];
  int64_t apex = -1;
  for (int k = 0; k < 4; k++)
    if (w.model.z0[w.model.tet[4 * w.model.cracks[0].tet[1] + k]] != 0) apex = w.model.tet[4 * w.model.cracks[0].tet[1] + k];
  double nz = w.model.z0[apex] > 0 ? 1 : -1, tan_phi = tan(30 * M_PI / 180);
  double squeeze = -0.5 * 2 * f_t / cp->k; /* half the peak opening, closed */
  double prev[3] = {0, 0, 0}, force[3], N_before = 0, N_after = 0, worst_ratio = 0, last_ratio = 0;
  int broke_at = -1, steps = 4000;
  for (int i = 1; i <= steps; i++) {
    double slip = 20 * 2 * coh / cp->k * i / steps; /* well past the shear peak */
    double sep[3] = {slip, 0, squeeze * nz};
    separate(s, sep, prev, force);
    memcpy(prev, sep, sizeof prev);
    double N = force[2] * nz, T = -force[0]; /* compression pushes side 1 out; friction pulls it back */
    if (broke_at < 0 && s->n_events == 1) broke_at = i, N_after = N;
    if (broke_at < 0) N_before = N;
    if (broke_at > 0 && i > broke_at + 10) {
      worst_ratio = fmax(worst_ratio, T / (tan_phi * N));
      last_ratio = T / (tan_phi * N);
    }
  }
  printf("compressed shear: broke at step %d, normal force %.6g N before, %.6g N after (%+.2e), friction at the end "
         "%.4f of tan(phi) N (largest %.4f)\n",
         broke_at, N_before, N_after, N_after / N_before - 1, last_ratio, worst_ratio);
  CHECK(broke_at > 0, "the compressed element breaks in shear");
  if (s->n_events == 1) CHECK(s->events[0].mode == FDEM_MODE_II, "mode %s", fdem_fracture_mode_name(s->events[0].mode));
  CHECK(N_before > 0 && fabs(N_after / N_before - 1) < 1e-6, "the normal force does not jump at the break: %.6g -> %.6g N",
        N_before, N_after);
  CHECK(worst_ratio < 1 + 1e-9, "friction at most tan(phi) N: %.6f", worst_ratio);
  CHECK(last_ratio > 0.99, "sliding friction is tan(phi) N: %.4f", last_ratio);
  free_world(&w);
}

/* Cohesion 0 and friction angle 0: a frictionless interface. Squeezed and
 * slid, it carries the compression penalty and no shear force (0 * inf
 * made NaN of it once). */
static void frictionless(void)
{
  world w;
  CHECK(two_tets(&w, 0, 0), "frictionless: two-tet world");
  fdem_sim *s = w.sim;
  const crack_params *cp = &s->crack_par[0];
  int64_t apex = -1;
  for (int k = 0; k < 4; k++)
    if (w.model.z0[w.model.tet[4 * w.model.cracks[0].tet[1] + k]] != 0) apex = w.model.tet[4 * w.model.cracks[0].tet[1] + k];
  double nz = w.model.z0[apex] > 0 ? 1 : -1, squeeze = -1e-6, prev[3] = {0, 0, 0}, force[3] = {0, 0, 0}, worst_t = 0;
  for (int i = 1; i <= 200; i++) {
    double sep[3] = {1e-4 * i / 200, 0, squeeze * nz * fmin(1.0, i / 20.0)};
    separate(s, sep, prev, force);
    memcpy(prev, sep, sizeof prev);
    worst_t = fmax(worst_t, fabs(force[0]) + fabs(force[1]));
  }
  double want = cp->k * -squeeze * s->crack_area0[0]; /* the penalty: k times the overlap times the area */
  printf("frictionless interface: normal force %.6g N (penalty %.6g N), largest shear force %.3g N\n", force[2] * nz, want,
         worst_t);
  CHECK(isfinite(force[0]) && isfinite(force[2]), "finite forces: %g %g", force[0], force[2]);
  CHECK(worst_t < 1e-9 * want, "a frictionless interface carries shear: %.3g N", worst_t);
  CHECK_REL(force[2] * nz, want, 1e-9, "compression penalty force");
  free_world(&w);
}

static void unload_reload(void)
{
  world w;
  CHECK(two_tets(&w, coh, 30), "two-tet world");
  fdem_sim *s = w.sim;
  const crack_params *cp = &s->crack_par[0];
  double A = s->crack_area0[0], prev[3] = {0, 0, 0}, force[3];
  double o_max = cp->o_p + 0.3 * cp->o_t;
  /* load to D = 0.3, unload to half, reload */
  double path[] = {0.25, 0.5, 0.75, 1.0, 0.5, 0.0, 0.5, 1.0};
  double got[8];
  for (int i = 0; i < 8; i++) {
    double sep[3] = {0, 0, path[i] * o_max};
    separate(s, sep, prev, force);
    got[i] = -force[2];
    memcpy(prev, sep, sizeof prev);
  }
  double z = z_of(0.3);
  CHECK_REL(got[3], A * z * f_t, 1e-6, "on the envelope at D = 0.3");
  CHECK_REL(got[4], A * z * f_t * 0.5, 1e-6, "unloading follows the secant (damage kept)");
  CHECK(fabs(got[5]) < 1e-9 * A * f_t, "back at zero opening: no force (%.3g N)", got[5]);
  CHECK_REL(got[6], got[4], 1e-12, "reloading retraces the secant, not the intact curve");
  CHECK_REL(got[7], got[3], 1e-9, "back on the envelope");
  CHECK_REL(s->crack_damage[0], 0.3, 1e-9, "damage remembered");
  free_world(&w);
}

/* Mixed mode: opening and sliding together, in proportion to their softening
 * lengths; the points fail when sqrt(dn^2 + ds^2) = 1. */
static void mixed_mode(void)
{
  world w;
  CHECK(two_tets(&w, coh, 30), "two-tet world");
  fdem_sim *s = w.sim;
  const crack_params *cp = &s->crack_par[0];
  double s_p = 2 * coh / cp->k, pre_s = 2.0 / 3.0 * coh * s_p;
  double s_t = (G_II - pre_s) / (s->softening_integral * coh);
  double prev[3] = {0, 0, 0}, force[3], broke_at = -1;
  int steps = 4000;
  for (int i = 1; i <= steps && broke_at < 0; i++) {
    double u = 1.2 * i / steps; /* fraction of the way to D = 1.2 along the diagonal */
    double dn = u / sqrt(2.0), ds = u / sqrt(2.0);
    double sep[3] = {s_p + ds * s_t, 0, cp->o_p + dn * cp->o_t};
    separate(s, sep, prev, force);
    memcpy(prev, sep, sizeof prev);
    if (s->n_events) broke_at = u;
  }
  CHECK(broke_at > 0, "mixed: broke");
  CHECK(fabs(broke_at - 1) < 2.0 / steps * 1.2 + 1e-12, "mixed: broke at D = %.4f, want 1", broke_at);
  CHECK(s->n_events == 1 && s->events[0].mode == FDEM_MODE_MIXED, "mixed: mode %s",
        s->n_events ? fdem_fracture_mode_name(s->events[0].mode) : "none");
  free_world(&w);
}

/* Breaking in a real run: same bits and same broken set on 1 and 2 threads. */
static void threads_agree(void)
{
#ifdef _OPENMP
  const char *json = TEST_PULLED_BAR_SCENE("\"end_time\": 1e-4");
  int64_t events[2] = {0, 0};
  double energy[2];
  int64_t *broken[2] = {NULL, NULL};
  int64_t nc = 0;
  for (int th = 1; th <= 2; th++) {
    omp_set_num_threads(th);
    world w;
    CHECK(make_world(&w, json), "bar world");
    fdem_error err = {0};
    CHECK(fdem_sim_run(w.sim, NULL, &err) == FDEM_OK, "run: %s", err.message);
    events[th - 1] = w.sim->n_events;
    energy[th - 1] = w.sim->energy.fracture + w.sim->energy.strain + w.sim->energy.kinetic;
    nc = w.sim->n_cracks;
    broken[th - 1] = malloc((size_t)(nc + 1) * sizeof(int64_t));
    for (int64_t i = 0; i < w.sim->n_events; i++) broken[th - 1][i] = w.sim->events[i].element;
    if (th == 2)
      printf("pulled bar: %lld of %lld crack elements broke (I %lld, II %lld, mixed %lld), fracture energy %.4g J, "
             "energy balance error %.2e\n", (long long)w.sim->n_events, (long long)nc, (long long)w.sim->n_broken[0],
             (long long)w.sim->n_broken[1], (long long)w.sim->n_broken[2], w.sim->energy.fracture,
             w.sim->energy.balance_error);
    if (th == 2) CHECK(w.sim->energy.balance_error < 0.02, "energy balance error %.3g with fracture", w.sim->energy.balance_error);
    free_world(&w);
  }
  CHECK(events[0] > 0, "the bar broke somewhere");
  CHECK(events[0] == events[1], "broken counts differ: %lld vs %lld", (long long)events[0], (long long)events[1]);
  CHECK(events[0] == events[1] && !memcmp(broken[0], broken[1], (size_t)events[0] * sizeof(int64_t)),
        "broken sets differ");
  CHECK(!memcmp(&energy[0], &energy[1], sizeof(double)), "energies differ: %.17g vs %.17g", energy[0], energy[1]);
  free(broken[0]);
  free(broken[1]);
  omp_set_num_threads(2);
#endif
}

/* A bar pulled slowly (velocity ramp, fixed far end) breaks at f_t x its
 * cross-section: the peak reaction within 15% (the crack faces of an
 * unstructured mesh are not all normal to the load, which raises it), all in
 * Mode I, and the bar is cut through (the reaction falls to a few percent). */
static void bar_in_tension(void)
{
  const char *json =
      "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.02, 0.02]}, \"mesh\": {\"size_far\": 0.01},"
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, \"damping_ratio\": 0.5,"
      "  \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
      "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"
      "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
      " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_xmin\"},"
      "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\","
      "    \"value\": {\"times\": [0, 1e-4], \"values\": [0, 0.005]}}],"
      " \"breakable\": {\"type\": \"all\"},"
      " \"damping\": {\"mass_proportional_ratio\": 0.5, \"mass_proportional_frequency\": 10000},"
      " \"run\": {\"end_time\": 2e-3}}";
  world w;
  CHECK(make_world(&w, json), "bar world");
  fdem_sim *s = w.sim;
  fdem_error err = {0};
  double peak = 0, worst = 0;
  while (!fdem_sim_done(s)) {
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    peak = fmax(peak, s->reactions[1].force[0]);
    worst = fmax(worst, s->energy.balance_error);
  }
  double fA = f_t * 0.02 * 0.02, final = s->reactions[1].force[0];
  printf("bar in tension: peak reaction %.4g N vs f_t A = %.4g N (%+.1f%%), final %.3g N, %lld broken (I %lld), "
         "worst energy balance error %.2e\n", peak, fA, 100 * (peak / fA - 1), final, (long long)s->n_events,
         (long long)s->n_broken[FDEM_MODE_I], worst);
  CHECK_REL(peak, fA, 0.15, "peak tensile force");
  CHECK(final < 0.05 * peak, "the bar is cut through: %.3g N left", final);
  CHECK(s->n_events > 0 && s->n_broken[FDEM_MODE_I] == s->n_events, "all breaks Mode I");
  CHECK(worst < 0.02, "energy balance error %.3g", worst);
  free_world(&w);
}

int main(void)
{
  frictionless();
  bar_in_tension();
  pure_mode(1, "Mode I");
  pure_mode(0, "Mode II");
  unload_reload();
  shear_break_under_compression();
  mixed_mode();
  threads_agree();
  return test_finish("test_crack");
}
