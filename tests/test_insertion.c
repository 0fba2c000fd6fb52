/* Adaptive insertion of crack elements (core/src/crack_insertion.c), checked
 * against what it must keep: momentum and the energy balance through
 * insertions and splits, the traction an element starts with against the
 * bar's own uniaxial stress, the same bits on 1 and 2 threads, and a load
 * that rises past the threshold and falls back inserts elements that never
 * break; the recovered vertex stress reproduces a linear stress field. */
#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

#define ROCK                                                                                                 \
  "\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, \"tensile_strength\": 0.5e6,"     \
  " \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1, \"mode_II_fracture_energy\": 10,"                   \
  " \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9, \"tangential_contact_penalty\": 200e9,"   \
  " \"fracture_penalty\": 100e9"
#define ADAPTIVE "\"breakable\": {\"type\": \"all\", \"insertion\": \"adaptive\"}"

/* A 100 x 20 x 20 mm bar on rollers at x min, its x max end moved along x
 * at VALUE (a time function), damped towards quasi-static, to END s. */
#define PULLED_BAR(VALUE, END)                                                                              \
  "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.02, 0.02]}, \"mesh\": {\"size_far\": 0.01},"          \
  " \"material\": {" ROCK ", \"damping_ratio\": 0.5},"                                                       \
  " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_xmin\", \"components\": [\"x\"]},"      \
  "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\", \"value\": " VALUE "}], " ADAPTIVE "," \
  " \"damping\": {\"mass_proportional_ratio\": 0.5, \"mass_proportional_frequency\": 10000},"                 \
  " \"run\": {\"end_time\": " END "}}"

/* What the balance leaves over: stored + dissipated - work in - initial (J). */
static double balance_residual(const fdem_energy *e)
{
  return e->kinetic + e->strain + e->damping + e->fracture + e->contact + e->fluid + e->flooding - e->external_work -
         e->injected - e->initial;
}

/* A free bar whose halves are thrown apart at 1 m/s, undamped: its middle
 * breaks at once and the pieces fly off, with contact. Nothing acts from
 * outside, so the momentum must stay what it was to round-off through
 * every insertion and split; and a step that inserts must not move the
 * energy balance more than a step that does not (the energy an element
 * starts with is booked as put in; without that it would jump by it). */
static void free_bar_flying_apart(double threshold)
{
  char json[2048];
  snprintf(json, sizeof json,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.06, 0.03, 0.03]}, \"mesh\": {\"size_far\": 0.008},"
           " \"material\": {" ROCK ", \"damping_ratio\": 0}, \"breakable\": {\"type\": \"all\", \"insertion\": \"adaptive\","
           " \"insertion_threshold\": %g}, \"run\": {\"end_time\": 6e-5}}", threshold);
  world w;
  CHECK(make_world(&w, json), "bar world");
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  const double v0 = 1.0;
  double p0[3] = {0, 0, 0}, scale = 0, ke = 0;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    double v = s->model->x0[n] > 0 ? v0 : s->model->x0[n] < 0 ? -v0 : 0;
    s->vx[n] = v;
    p0[0] += s->mass[n] * v;
    scale += s->mass[n] * fabs(v);
    ke += 0.5 * s->mass_eff[n] * v * v;
  }
  s->energy.initial += ke; /* the kinetic energy given (product form: v_{-1/2} = v_{1/2} at rest) */
  fdem_error err = {0};
  double worst_p = 0, jump_insert = 0, jump_other = 0, booked = 0, prev = balance_residual(&s->energy);
  int64_t steps_inserting = 0;
  while (!fdem_sim_done(s)) {
    int64_t before = s->ins.inserted;
    double booked_before = s->ins.inserted_energy;
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    double p[3] = {0, 0, 0};
    for (int64_t n = 0; n < s->n_nodes; n++) p[0] += s->mass[n] * s->vx[n], p[1] += s->mass[n] * s->vy[n], p[2] += s->mass[n] * s->vz[n];
    worst_p = fmax(worst_p, sqrt((p[0] - p0[0]) * (p[0] - p0[0]) + p[1] * p[1] + p[2] * p[2]) / scale);
    double r = balance_residual(&s->energy), jump = fabs(r - prev) / ke;
    prev = r;
    if (s->ins.inserted > before) jump_insert = fmax(jump_insert, jump), steps_inserting++;
    else if (s->step > 1) jump_other = fmax(jump_other, jump);
    booked = fmax(booked, (s->ins.inserted_energy - booked_before) / ke);
  }
  printf("free bar thrown apart, threshold %.2f: %lld of %lld elements inserted (on %lld steps; %lld past their "
         "strength, capped), %lld broken; momentum drift %.2e of sum m|v|; largest change of the energy balance in a step "
         "%.2e of the kinetic energy given (%.2e on steps that insert); up to %.2e of it booked at insertion in a step\n",
         threshold, (long long)s->ins.inserted, (long long)s->n_cracks, (long long)steps_inserting, (long long)s->ins.late,
         (long long)s->n_events, worst_p, jump_other, jump_insert, booked);
  /* At 0.95 the first step's jump of stress (the halves meet at 2 m/s) is past many faces' strength. */
  if (threshold > 0.9) CHECK(s->ins.late > 0, "late insertions happen: %lld", (long long)s->ins.late);
  CHECK(s->ins.inserted > 0 && s->ins.inserted < s->n_cracks, "some elements inserted, not all: %lld", (long long)s->ins.inserted);
  CHECK(s->n_events > 0, "the bar broke");
  CHECK(worst_p < 1e-13, "momentum drift %.3g", worst_p);
  CHECK(jump_insert <= 2 * jump_other + 1e-14, "a step that inserts moves the balance by %.3g, others by up to %.3g",
        jump_insert, jump_other);
  /* The check above can fail: unbooked, the energy inserted elements start with would be this jump. */
  CHECK(booked > 10 * jump_other, "the energy booked at insertion (%.3g) is not far above the balance's noise", booked);
  /* The step fell as elements were inserted, and those steps are among the
   * inserting ones whose balance and momentum were checked above. */
  printf("  the step: %.4g s at the start, %.4g s at the end (%lld changes)\n", s->dt0, s->dt, (long long)s->dt_changes);
  CHECK(s->dt_changes >= 1 && s->dt < s->dt0, "the step fell as elements were inserted (%lld changes)", (long long)s->dt_changes);
  free_world(&w);
}

/* The time step follows the crack elements that exist: with none (adaptive
 * insertion before any insertion) it is the plain continuum's to the bit;
 * it falls as they are inserted, each time to what the existing ones need,
 * so never below what every element of the region needs (initial
 * insertion's step).
 * The energy and momentum across a fall: free_bar_flying_apart. */
static void step_follows_what_exists(void)
{
  const char *variants[] = {"", ", \"breakable\": {\"type\": \"all\"}", ", " ADAPTIVE};
  double dt[3] = {0, 0, 0};
  world w[3];
  for (int i = 0; i < 3; i++) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"geometry\": {\"type\": \"box\", \"size\": [0.06, 0.03, 0.03]}, \"mesh\": {\"size_far\": 0.01},"
             " \"material\": {" ROCK ", \"damping_ratio\": 0.5},"
             " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_xmin\"},"
             "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\", \"value\": 0.5}]%s,"
             " \"run\": {\"end_time\": 1e-4}}",
             variants[i]);
    CHECK(make_world(&w[i], json), "bar world %d", i);
    if (!w[i].sim) return;
    dt[i] = w[i].sim->dt;
  }
  fdem_sim *s = w[2].sim;
  CHECK(dt[2] == dt[0], "no crack element yet, the continuum's step: %.6g against %.6g s", dt[2], dt[0]);
  CHECK(dt[1] < 0.8 * dt[0], "every element there: the crack penalty governs (%.4g against %.4g s)", dt[1], dt[0]);
  fdem_error err = {0};
  int64_t rows = 0, falls = 0;
  double last = s->dt;
  while (!fdem_sim_done(s)) {
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    if (s->dt != last) {
      falls++;
      CHECK(s->dt < last, "the step only falls");
    }
    last = s->dt, rows++;
  }
  printf("pulled bar: step %.4g s with no crack element (the continuum's %.4g), %.4g s after %lld insertions "
         "(%lld changes); initial insertion's %.4g s; %lld broken\n",
         s->dt0, dt[0], s->dt, (long long)s->ins.inserted, (long long)s->dt_changes, dt[1], (long long)s->n_events);
  CHECK(s->n_events > 0 && falls == s->dt_changes && falls >= 1, "the bar broke, the step fell %lld times", (long long)falls);
  CHECK(s->dt >= dt[1] * (1 - 1e-12), "never below initial insertion's step: %.6g against %.6g",
        s->dt, dt[1]);
  CHECK(fabs(s->time - s->scene->run.end_time) < s->dt, "the time adds up over the changes: %.9g s", s->time);
  for (int i = 0; i < 3; i++) free_world(&w[i]);
}

/* A bar pulled slowly along x: at the step the first elements are inserted,
 * the traction each one starts with is the bar's uniaxial stress sigma =
 * reaction / area resolved on its face (sigma (n.x)^2 normal, sigma (n.x)
 * sqrt(1 - (n.x)^2) shear). The stress in the tets is not exactly uniform
 * (the wave of the ramp, the fixed end's constraint), hence the tolerance:
 * the RMS of the differences over the elements inserted, relative to sigma. */
static void traction_at_insertion(void)
{
  const char *json = PULLED_BAR("{\"times\": [0, 1e-4], \"values\": [0, 0.005]}", "2e-3");
  world w;
  CHECK(make_world(&w, json), "bar world");
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  fdem_error err = {0};
  while (!fdem_sim_done(s) && s->ins.inserted == 0)
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
  CHECK(s->ins.n_new > 0, "elements inserted");
  double sigma = s->reactions[1].force[0] / (0.02 * 0.02), sum2 = 0, top = 0;
  const double *slots = s->corner_force + 12 * s->n_tets;
  for (int64_t i = 0; i < s->ins.n_new; i++) {
    int64_t c = s->ins.new_list[i];
    const int64_t *nd = s->model->cracks[c].node[0];
    double u[3] = {s->x[nd[1]] - s->x[nd[0]], s->y[nd[1]] - s->y[nd[0]], s->z[nd[1]] - s->z[nd[0]]};
    double v[3] = {s->x[nd[2]] - s->x[nd[0]], s->y[nd[2]] - s->y[nd[0]], s->z[nd[2]] - s->z[nd[0]]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), t[3] = {0, 0, 0};
    for (int d = 0; d < 3; d++) n[d] /= ln;
    /* The element's force on side 0, summed over its vertices, is its traction times its area. */
    for (int k = 0; k < 3; k++)
      for (int d = 0; d < 3; d++) t[d] += slots[9 * c + 3 * k + d] / s->crack_area0[c];
    double tn = t[0] * n[0] + t[1] * n[1] + t[2] * n[2], ts = 0;
    for (int d = 0; d < 3; d++) ts += (t[d] - tn * n[d]) * (t[d] - tn * n[d]);
    ts = sqrt(ts);
    double cx = fabs(n[0]), want_n = sigma * cx * cx, want_s = sigma * cx * sqrt(fmax(0, 1 - cx * cx));
    sum2 += (tn - want_n) * (tn - want_n) + (ts - want_s) * (ts - want_s);
    top = fmax(top, tn / s->crack_par[c].f_t);
  }
  double rms = sqrt(sum2 / (double)s->ins.n_new) / sigma;
  printf("first insertion at t = %.4g s: %lld elements, bar stress %.4g MPa (%.2f f_t); their starting traction "
         "against the bar's stress on their faces: RMS difference %.1f%% of it; the highest normal traction %.2f f_t\n",
         s->time, (long long)s->ins.n_new, sigma / 1e6, sigma / 0.5e6, 100 * rms, top);
  CHECK(sigma > 0.4 * 0.5e6 && sigma < 0.7 * 0.5e6, "first insertion near half the strength: %.3g MPa", sigma / 1e6);
  CHECK(rms < 0.05, "starting tractions %.3g (RMS, of sigma) from the bar's stress", rms);
  CHECK(s->ins.late == 0, "no element inserted past its strength");
  free_world(&w);
}

/* A bar torn apart from a fixed end, adaptive, with an interior (groups that only their
 * tets read: group_gather.c). */
#define TORN_BAR                                                                                                     \
  "{\"geometry\": {\"type\": \"box\", \"size\": [0.06, 0.03, 0.03]}, \"mesh\": {\"size_far\": 0.005},"             \
  " \"material\": {" ROCK ", \"damping_ratio\": 0.5},"                                                                 \
  " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_xmin\"},"                                       \
  "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\", \"value\": 0.5}], " ADAPTIVE ","     \
  " \"run\": {\"end_time\": 1e-4}}"

/* The torn bar, adaptive, on 1 and 2 threads: the same
 * elements inserted and broken, the same positions and energies, bit for bit. */
static void threads_agree(void)
{
#ifdef _OPENMP
  const char *json = TORN_BAR;
  double *x[2] = {NULL, NULL}, energy[2][3];
  int64_t n[2] = {0, 0}, inserted[2], events[2];
  for (int th = 1; th <= 2; th++) {
    omp_set_num_threads(th);
    world w;
    CHECK(make_world(&w, json), "bar world");
    if (!w.sim) return;
    fdem_error err = {0};
    CHECK(fdem_sim_run(w.sim, NULL, &err) == FDEM_OK, "run: %s", err.message);
    fdem_sim *s = w.sim;
    n[th - 1] = s->n_nodes;
    x[th - 1] = malloc((size_t)s->n_nodes * 3 * sizeof(double));
    for (int64_t i = 0; i < s->n_nodes; i++)
      x[th - 1][3 * i] = s->x[i], x[th - 1][3 * i + 1] = s->y[i], x[th - 1][3 * i + 2] = s->z[i];
    energy[th - 1][0] = s->energy.kinetic, energy[th - 1][1] = s->energy.strain, energy[th - 1][2] = s->energy.initial;
    inserted[th - 1] = s->ins.inserted, events[th - 1] = s->n_events;
    if (th == 2)
      printf("torn bar, adaptive, 1 and 2 threads: %lld inserted, %lld broken\n", (long long)inserted[1], (long long)events[1]);
    free_world(&w);
  }
  CHECK(inserted[0] > 0 && events[0] > 0, "elements inserted (%lld) and broken (%lld)", (long long)inserted[0], (long long)events[0]);
  CHECK(inserted[0] == inserted[1] && events[0] == events[1], "counts differ");
  CHECK(n[0] == n[1] && !memcmp(x[0], x[1], (size_t)n[0] * 3 * sizeof(double)), "positions differ");
  CHECK(!memcmp(energy[0], energy[1], sizeof energy[0]), "energies differ");
  free(x[0]);
  free(x[1]);
  omp_set_num_threads(2);
#endif
}

/* The members of a group that only its tets read are not written every
 * step (group_gather.c): the tets read the leader. Were anything in the
 * step to read such a member, it would read a stale state in a run left
 * alone and the right one in a run handed back to its caller after every
 * step (that syncs every member): the two must be the same bits, with
 * elements inserted, groups split and elements broken on the way. */
static void lazy_members_never_read(void)
{
  const char *json = TORN_BAR;
  double *x[2] = {NULL, NULL}, energy[2][3];
  int64_t n[2] = {0, 0}, events[2] = {0, 0}, inserted = 0, lagging = 0;
  for (int stepwise = 0; stepwise < 2; stepwise++) {
    world w;
    CHECK(make_world(&w, json), "bar world");
    if (!w.sim) return;
    fdem_sim *s = w.sim;
    fdem_error err = {0};
    if (stepwise) {
      while (!fdem_sim_done(s)) {
        CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
        /* After each call every member holds its leader's state. */
        for (int64_t i = 0; i < s->n_nodes; i++) {
          int64_t L = s->ins.leader[i];
          lagging += s->x[i] != s->x[L] || s->y[i] != s->y[L] || s->z[i] != s->z[L] || s->vx[i] != s->vx[L];
        }
      }
    } else {
      CHECK(fdem_sim_run(s, NULL, &err) == FDEM_OK, "run: %s", err.message);
    }
    n[stepwise] = s->n_nodes;
    x[stepwise] = malloc((size_t)s->n_nodes * 3 * sizeof(double));
    for (int64_t i = 0; i < s->n_nodes; i++)
      x[stepwise][3 * i] = s->x[i], x[stepwise][3 * i + 1] = s->y[i], x[stepwise][3 * i + 2] = s->z[i];
    energy[stepwise][0] = s->energy.kinetic, energy[stepwise][1] = s->energy.strain, energy[stepwise][2] = s->energy.initial;
    events[stepwise] = s->n_events, inserted = s->ins.inserted;
    free_world(&w);
  }
  printf("torn bar, adaptive, in one call and step by step: %lld inserted, %lld broken\n", (long long)inserted,
         (long long)events[1]);
  CHECK(inserted > 0 && events[1] > 0, "elements inserted (%lld) and broken (%lld)", (long long)inserted, (long long)events[1]);
  CHECK(lagging == 0, "%lld members did not hold their leader's state after a call", (long long)lagging);
  CHECK(events[0] == events[1], "broken counts differ: %lld and %lld", (long long)events[0], (long long)events[1]);
  CHECK(n[0] == n[1] && !memcmp(x[0], x[1], (size_t)n[0] * 3 * sizeof(double)), "positions differ");
  CHECK(!memcmp(energy[0], energy[1], sizeof energy[0]), "energies differ");
  free(x[0]);
  free(x[1]);
}

/* The bar stretched to about 0.65 f_t and let back to rest: faces are
 * inserted on the way up and nothing is damaged. At rest the inserted
 * elements keep what their start left (docs/formulation.md, "Adaptive
 * insertion"): an element's natural state is its offset, so where faces
 * were inserted the rock is as if shortened by their offsets, a strain of
 * about kappa theta f_t / p_f (kappa = 3.74 faces crossed per length,
 * test_wave; theta the threshold), held by the fixed ends as a residual
 * tension of at most E kappa theta f_t / p_f = 0.19 f_t (all of the bar
 * inserted). Each inserted element unloads along its own curve, so none
 * ends above the traction it started with (theta f_t). */
static void rise_and_fall(void)
{
  /* The end moves 3.25e-6 m out and back (strain 3.25e-5, 0.65 f_t / E). */
  const char *json =
      PULLED_BAR("{\"times\": [0, 4e-4, 8e-4, 1.2e-3, 1.6e-3], \"values\": [0, 0.008125, 0, -0.008125, 0]}", "2.4e-3");
  world w;
  CHECK(make_world(&w, json), "bar world");
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  fdem_error err = {0};
  double peak = 0;
  while (!fdem_sim_done(s)) {
    CHECK(fdem_sim_advance(s, 1, NULL, &err) == FDEM_OK, "step: %s", err.message);
    peak = fmax(peak, s->reactions[1].force[0]);
  }
  double damage = 0, tmax = 0;
  const double *slots = s->corner_force + 12 * s->n_tets;
  for (int64_t c = 0; c < s->n_cracks; c++) {
    damage = fmax(damage, fdem_sim_crack_damage(s, c));
    double t = 0;
    for (int d = 0; d < 3; d++) {
      double f = slots[9 * c + d] + slots[9 * c + 3 + d] + slots[9 * c + 6 + d];
      t += f * f;
    }
    tmax = fmax(tmax, sqrt(t) / s->crack_area0[c]);
  }
  double final = s->reactions[1].force[0], fA = 0.5e6 * 0.02 * 0.02;
  printf("rise and fall: peak reaction %.3g f_t A, %lld inserted, %lld broken, largest damage %.3g; at rest: reaction "
         "%.3g f_t A, largest traction of an inserted element %.3g f_t\n",
         peak / fA, (long long)s->ins.inserted, (long long)s->n_events, damage, final / fA, tmax / 0.5e6);
  CHECK(peak > 0.55 * fA && peak < 0.8 * fA, "the load peaked at %.3g f_t A", peak / fA);
  CHECK(s->ins.inserted > 0, "faces were inserted on the way up");
  CHECK(s->n_events == 0 && damage == 0, "nothing broken or damaged (%lld, D = %.3g)", (long long)s->n_events, damage);
  CHECK(fabs(final) < 3.74 * 0.1 * 0.5 * fA, "residual reaction at rest %.3g f_t A", final / fA);
  CHECK(tmax < 0.5 * 0.5e6, "inserted elements unloaded below their start: %.3g f_t", tmax / 0.5e6);
  free_world(&w);
}

/* The vertex stress that the check reads (stress_recovery.c) is a linear
 * fit of the tets' stresses: it must give a linearly varying stress field
 * exactly at every vertex whose patch was fitted, the cavity wall's
 * included (where the face mean lags the wall's own stress: the reason it
 * exists). The field is written into the tets' corner forces as the tets
 * would, sampled at each tet's centroid. */
static void recovery_reproduces_linear_stress(void)
{
  world w;
  CHECK(make_world(&w, "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.1, 0.1, 0.1],"
                       "   \"cavity\": {\"shape\": \"cylinder\", \"radius\": 0.01, \"length\": 0.04, \"axis\": [0, 0, 1]}},"
                       " \"mesh\": {\"size_near\": 0.005, \"size_far\": 0.02}, \"material\": {" ROCK "},"
                       " \"breakable\": {\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.02,"
                       "   \"insertion\": \"adaptive\"}, \"run\": {\"end_time\": 1e-5}}"),
        "cavity world");
  if (!w.sim) return;
  fdem_sim *s = w.sim;
  const fdem_model *m = s->model;
  /* P(X) = A + B_0 x + B_1 y + B_2 z, MPa and MPa per 10 mm, not symmetric. */
  double A[9], B[3][9];
  for (int k = 0; k < 9; k++) {
    A[k] = 1e6 * (k - 4);
    for (int d = 0; d < 3; d++) B[d][k] = 1e8 * ((k * 7 + d * 3) % 5 - 2);
  }
  for (int64_t t = 0; t < s->n_tets; t++) {
    double c[3] = {0, 0, 0}, P[9];
    for (int k = 0; k < 4; k++) {
      int64_t n = m->tet[4 * t + k];
      c[0] += 0.25 * m->x0[n], c[1] += 0.25 * m->y0[n], c[2] += 0.25 * m->z0[n];
    }
    for (int k = 0; k < 9; k++) P[k] = A[k] + B[0][k] * c[0] + B[1][k] * c[1] + B[2][k] * c[2];
    const double *Di = &s->tc.dm_inv[9 * t]; /* h_j = -V0 P Dm^-T e_j, corners j = 1..3 */
    for (int j = 0; j < 3; j++)
      for (int a = 0; a < 3; a++)
        s->corner_force[12 * t + 3 * (j + 1) + a] =
            -s->tc.volume0[t] * (P[3 * a] * Di[3 * j] + P[3 * a + 1] * Di[3 * j + 1] + P[3 * a + 2] * Di[3 * j + 2]);
  }
  recovery_update(s);
  const insertion_state *in = &s->ins;
  int sid = fdem_model_find_surface(m, "cavity");
  uint8_t *wall = calloc((size_t)s->n_nodes, 1);
  for (int64_t f = m->surface_offset[sid]; f < m->surface_offset[sid + 1]; f++)
    for (int k = 0; k < 3; k++) wall[m->faces[f].node[k]] = 1;
  int64_t exact = 0, wall_vertices = 0, wall_exact = 0;
  double worst_wall = 0;
  for (int64_t v = 0; v < in->n_rec_vertices; v++) {
    int64_t n = in->rec_vertex_node[v];
    double err = 0, X[3] = {m->x0[n], m->y0[n], m->z0[n]};
    for (int k = 0; k < 9; k++)
      err = fmax(err, fabs(in->rec_vertex_stress[9 * v + k] - (A[k] + B[0][k] * X[0] + B[1][k] * X[1] + B[2][k] * X[2])));
    int ok = err < 1e-8 * 1e7; /* round-off of MPa-sized sums */
    int on_wall = 0;
    for (int64_t c = 0; c < s->n_nodes && !on_wall; c++) on_wall = wall[c] && m->node_origin[c] == m->node_origin[n];
    exact += ok;
    if (on_wall) wall_vertices++, wall_exact += ok, worst_wall = fmax(worst_wall, err);
  }
  printf("recovery: %lld of %lld vertices exact, %lld of %lld on the cavity wall (worst there %.3g Pa)\n",
         (long long)exact, (long long)in->n_rec_vertices, (long long)wall_exact, (long long)wall_vertices, worst_wall);
  CHECK(wall_vertices > 20 && wall_exact == wall_vertices, "a linear field at the wall: %lld of %lld exact",
        (long long)wall_exact, (long long)wall_vertices);
  CHECK(exact >= 0.95 * in->n_rec_vertices, "a linear field: %lld of %lld vertices exact", (long long)exact,
        (long long)in->n_rec_vertices);
  free(wall);
  free_world(&w);
}

int main(void)
{
  recovery_reproduces_linear_stress();
  step_follows_what_exists();
  free_bar_flying_apart(0.5);
  free_bar_flying_apart(0.95);
  traction_at_insertion();
  rise_and_fall();
  threads_agree();
  lazy_members_never_read();
  return test_finish("test_insertion");
}
