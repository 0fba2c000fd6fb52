/* The deformable solid: patch test, rigid rotation, confined in-situ block,
 * same bits for 1 and 2 threads. */
#ifdef _OPENMP
#include <omp.h>
#endif

#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

static const char *box_scene =
    "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.08, 0.06]}, \"mesh\": {\"size_far\": 0.02},"
    " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27},"
    " \"run\": {\"end_time\": 1e-4}}";

/* Net force on each node from the tets' corner slots. */
static void node_force(const fdem_sim *s, int64_t n, double f[3])
{
  f[0] = f[1] = f[2] = 0;
  for (int64_t i = s->corner_start[n]; i < s->corner_start[n + 1]; i++)
    for (int k = 0; k < 3; k++)
      f[k] += (s->corner_list[i] & 1 ? -1 : 1) * s->corner_force[3 * (s->corner_list[i] >> 1) + k];
}

static void deform(fdem_sim *s, const double A[9], const double c[3])
{
  const fdem_model *m = s->model;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    double X[3] = {m->x0[n], m->y0[n], m->z0[n]};
    s->x[n] = A[0] * X[0] + A[1] * X[1] + A[2] * X[2] + c[0];
    s->y[n] = A[3] * X[0] + A[4] * X[1] + A[5] * X[2] + c[1];
    s->z[n] = A[6] * X[0] + A[7] * X[1] + A[8] * X[2] + c[2];
  }
}

static void test_patch(void)
{
  world w;
  CHECK(make_world(&w, box_scene), "box world");
  fdem_sim *s = w.sim;
  /* A general homogeneous deformation (stretch, shear, some rotation). */
  const double F[9] = {1.01, 0.004, -0.002, 0.003, 0.995, 0.006, -0.001, 0.002, 1.007};
  const double c[3] = {0.01, -0.02, 0.005};
  deform(s, F, c);
  CHECK(solid_forces(s) < 0, "no inverted tets");
  /* Closed form: sigma = mu/J (F F^T - I) + lambda ln(J)/J I */
  double J = F[0] * (F[4] * F[8] - F[5] * F[7]) - F[1] * (F[3] * F[8] - F[5] * F[6]) + F[2] * (F[3] * F[7] - F[4] * F[6]);
  double mu = 10e9 / (2 * 1.27), lam = 10e9 * 0.27 / (1.27 * 0.46), B[9];
  for (int r = 0; r < 3; r++)
    for (int q = 0; q < 3; q++) B[3 * r + q] = F[3 * r] * F[3 * q] + F[3 * r + 1] * F[3 * q + 1] + F[3 * r + 2] * F[3 * q + 2];
  double want[6] = {mu / J * (B[0] - 1) + lam * log(J) / J, mu / J * (B[4] - 1) + lam * log(J) / J,
                    mu / J * (B[8] - 1) + lam * log(J) / J, mu / J * B[5], mu / J * B[2], mu / J * B[1]};
  double worst = 0;
  for (int64_t t = 0; t < s->n_tets; t++) {
    double sg[6];
    solid_tet_stress(s, t, sg);
    for (int k = 0; k < 6; k++) worst = fmax(worst, fabs(sg[k] - want[k]));
  }
  double scale = fabs(want[0]);
  CHECK(worst < 1e-9 * scale, "patch test: stress off by %.3g Pa (scale %.3g Pa)", worst, scale);
  /* Interior nodes carry no net force under uniform stress. */
  uint8_t *on_boundary = calloc((size_t)s->n_nodes, 1);
  for (int64_t f = 0; f < w.model.n_boundary_faces; f++)
    for (int k = 0; k < 3; k++) on_boundary[w.model.boundary[f].node[k]] = 1;
  double fmax_in = 0, fmax_all = 0;
  int interior = 0;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    double f[3];
    node_force(s, n, f);
    double m = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    fmax_all = fmax(fmax_all, m);
    if (!on_boundary[n]) fmax_in = fmax(fmax_in, m), interior++;
  }
  CHECK(interior > 0, "the mesh has interior nodes");
  CHECK(fmax_in < 1e-9 * fmax_all, "patch test: interior force %.3g N vs boundary %.3g N", fmax_in, fmax_all);
  free(on_boundary);
  free_world(&w);
}

static void test_rotation(void)
{
  world w;
  CHECK(make_world(&w, box_scene), "box world");
  fdem_sim *s = w.sim;
  /* 90 degrees about (1, 1, 1)/sqrt(3): a cyclic permutation of the axes... plus a translation. */
  double ax[3] = {1 / sqrt(3.0), 1 / sqrt(3.0), 1 / sqrt(3.0)}, th = M_PI / 2, R[9];
  double cth = cos(th), sth = sin(th);
  for (int r = 0; r < 3; r++)
    for (int q = 0; q < 3; q++) {
      double cross = 0;
      if (r != q) {
        int k = 3 - r - q;
        double sign = ((r + 1) % 3 == q) ? -1 : 1;
        cross = sign * ax[k];
      }
      R[3 * r + q] = cth * (r == q) + (1 - cth) * ax[r] * ax[q] + sth * cross;
    }
  double c[3] = {0.3, -0.1, 0.2};
  deform(s, R, c);
  CHECK(solid_forces(s) < 0, "no inverted tets");
  double worst = 0, energy = 0;
  for (int64_t t = 0; t < s->n_tets; t++) {
    double sg[6];
    solid_tet_stress(s, t, sg);
    for (int k = 0; k < 6; k++) worst = fmax(worst, fabs(sg[k]));
    energy += s->tet_energy[t];
  }
  /* Round-off of coordinates ~0.3 m over 0.02 m elements: strains ~1e-14. */
  CHECK(worst < 1e-3, "rigid rotation creates stress: %.3g Pa (E = 1e10 Pa)", worst);
  /* Energy round-off is eps x mu V here (~1e-10 J); a real strain of 1e-7
   * would store E eps^2 V / 2 ~ 2e-8 J. */
  CHECK(fabs(energy) < 1e-14 * 10e9 * 0.1 * 0.08 * 0.06, "rigid rotation creates strain energy: %.3g J", energy);
  free_world(&w);
}

/* A free block under an in-situ stress with rotated principal axes stays at
 * rest: the plain continuum, and the same block breakable with crack
 * elements on every face, inserted at the start (they start carrying the
 * stress) or adaptively (dormant faces, then the continuum). Before the
 * elements carried it, initial insertion left every node copy out of
 * balance by S0 N A / 3: the block rang at ~1 m/s. */
static void test_in_situ(void)
{
  const char *breakable[] = {"", ", \"breakable\": {\"type\": \"all\"}",
                             ", \"breakable\": {\"type\": \"all\", \"insertion\": \"adaptive\"}"};
  for (int b = 0; b < 3; b++) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.08, 0.06]}, \"mesh\": {\"size_far\": 0.02},"
             " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"
             "   \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
             "   \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"fracture_penalty\": 100e9,"
             "   \"normal_contact_penalty\": 200e9, \"tangential_contact_penalty\": 200e9},"
             " \"in_situ_stress\": {\"principal_stresses\": [-5e6, -10e6, -15e6],"
             "   \"directions\": [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1]]}%s,"
             " \"run\": {\"end_time\": 1e-4}}",
             breakable[b]);
    world w;
    CHECK(make_world(&w, json), "in-situ world %d", b);
    CHECK(b == 0 || w.sim->n_cracks > 0, "crack elements in the breakable block");
    fdem_error err = {0};
    CHECK(fdem_sim_advance(w.sim, 500, NULL, &err) == FDEM_OK, "run: %s", err.message);
    double vmax = 0, umax = 0;
    for (int64_t n = 0; n < w.sim->n_nodes; n++) {
      vmax = fmax(vmax, fabs(w.sim->vx[n]) + fabs(w.sim->vy[n]) + fabs(w.sim->vz[n]));
      umax = fmax(umax, fabs(w.sim->x[n] - w.model.x0[n]) + fabs(w.sim->y[n] - w.model.y0[n]) + fabs(w.sim->z[n] - w.model.z0[n]));
    }
    /* A 15 MPa load unbalanced by one part in 1e6 would move nodes ~1e-9 m
     * here; the crack elements' compression alone is S0 / k ~ 3e-6 m. */
    printf("in-situ block %d (%lld crack elements): |v| %.3g m/s, |u| %.3g m\n", b, (long long)w.sim->n_cracks, vmax, umax);
    CHECK(vmax < 1e-9 && umax < 1e-13, "confined block %d moves: |v| %.3g m/s, |u| %.3g m", b, vmax, umax);
    free_world(&w);
  }
}

/* The same dynamic run on 1 and 2 threads gives the same bits. */
static void test_determinism(void)
{
#ifdef _OPENMP
  const char *json =
      "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.1, 0.1, 0.1],"
      "   \"cavity\": {\"shape\": \"sphere\", \"radius\": 0.015}},"
      " \"mesh\": {\"size_near\": 0.008, \"size_far\": 0.02},"
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, \"damping_ratio\": 0.3},"
      " \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"cavity\", \"value\": {\"times\": [0, 1e-5], \"values\": [0, 1e6]}},"
      "   {\"type\": \"fixed\", \"surface\": \"box_zmin\", \"components\": [\"z\"]},"
      "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\", \"value\": 0.01}],"
      " \"gravity\": [0, 0, -9.81], \"run\": {\"end_time\": 1e-4}}";
  double *pos[2] = {NULL, NULL};
  double energy[2];
  int64_t n = 0;
  for (int threads = 1; threads <= 2; threads++) {
    omp_set_num_threads(threads);
    world w;
    CHECK(make_world(&w, json), "world");
    fdem_error err = {0};
    CHECK(fdem_sim_advance(w.sim, 300, NULL, &err) == FDEM_OK, "run: %s", err.message);
    n = w.sim->n_nodes;
    pos[threads - 1] = malloc((size_t)(3 * n) * sizeof(double));
    memcpy(pos[threads - 1], w.sim->x, (size_t)n * sizeof(double));
    memcpy(pos[threads - 1] + n, w.sim->vy, (size_t)n * sizeof(double));
    memcpy(pos[threads - 1] + 2 * n, w.sim->z, (size_t)n * sizeof(double));
    energy[threads - 1] = w.sim->energy.strain + w.sim->energy.kinetic + w.sim->energy.damping;
    free_world(&w);
  }
  CHECK(memcmp(pos[0], pos[1], (size_t)(3 * n) * sizeof(double)) == 0, "positions differ between 1 and 2 threads");
  CHECK(memcmp(&energy[0], &energy[1], sizeof(double)) == 0, "energies differ: %.17g vs %.17g", energy[0], energy[1]);
  free(pos[0]);
  free(pos[1]);
  omp_set_num_threads(2);
#endif
}

/* Crack elements carry no force when both sides follow one homogeneous
 * deformation (the patch test of an all-breakable mesh). */
static void test_bonded_cracks(void)
{
  const char *json =
      "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.08, 0.06]}, \"mesh\": {\"size_far\": 0.03},"
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"
      "  \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
      "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"
      "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
      " \"breakable\": {\"type\": \"all\"}, \"run\": {\"end_time\": 1e-4}}";
  world w;
  CHECK(make_world(&w, json), "breakable world");
  fdem_sim *s = w.sim;
  CHECK(s->n_cracks > 0 && s->n_nodes == 4 * s->n_tets, "all breakable: %lld cracks", (long long)s->n_cracks);
  CHECK(s->dt_limit == FDEM_DT_CRACK, "the crack penalty sets the step (p_f = 10 E)");
  const double F[9] = {1.01, 0.004, -0.002, 0.003, 0.995, 0.006, -0.001, 0.002, 1.007}, c[3] = {0, 0, 0};
  deform(s, F, c);
  crack_forces(s);
  double e = 0, fmax_c = 0;
  for (int64_t k = 0; k < s->n_cracks; k++) e += s->crack_energy[k];
  for (int64_t i = 0; i < 9 * s->n_cracks; i++) fmax_c = fmax(fmax_c, fabs(s->corner_force[12 * s->n_tets + i]));
  CHECK(e < 1e-20 && fmax_c < 1e-6, "homogeneous deformation loads cracks: %.3g J, %.3g N", e, fmax_c);
  free_world(&w);
}

/* A free cube under 1 MPa all round stores p^2 V / (2 K): constant-strain
 * tets represent a uniform state exactly, up to the finite-strain difference. */
static void test_hydrostatic(void)
{
  const char *json =
      "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.1, 0.1]}, \"mesh\": {\"size_far\": 0.02},"
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27},"
      " \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"outer\","
      "   \"value\": {\"times\": [0, 5e-4], \"values\": [0, 1e6]}}],"
      " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000},"
      " \"run\": {\"end_time\": 2.5e-3}}";
  world w;
  CHECK(make_world(&w, json), "cube world");
  fdem_error err = {0};
  CHECK(fdem_sim_run(w.sim, NULL, &err) == FDEM_OK, "run: %s", err.message);
  double K = 10e9 / (3 * (1 - 2 * 0.27)), want = 0.5 * 1e6 * 1e6 / K * 1e-3;
  printf("hydrostatic cube: strain energy %.6g J, closed form %.6g J (%+.3f%%)\n", w.sim->energy.strain, want,
         100 * (w.sim->energy.strain / want - 1));
  CHECK_REL(w.sim->energy.strain, want, 2e-3, "hydrostatic strain energy");
  free_world(&w);
}

/* R = rotation by th about the unit axis a. */
static void rotation(const double a[3], double th, double R[9])
{
  double c = cos(th), sn = sin(th);
  double K[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
  for (int r = 0; r < 3; r++)
    for (int q = 0; q < 3; q++) R[3 * r + q] = c * (r == q) + (1 - c) * a[r] * a[q] + sn * K[3 * r + q];
}

static void matmul3(const double A[9], const double B[9], double C[9])
{
  for (int r = 0; r < 3; r++)
    for (int q = 0; q < 3; q++) C[3 * r + q] = A[3 * r] * B[q] + A[3 * r + 1] * B[3 + q] + A[3 * r + 2] * B[6 + q];
}

/* Objective viscous damping: a body rotated by 30, 60, 90 and 180 degrees
 * and then deformed dissipates what it does unrotated, J eta D:D V with
 * D = sym(Fdot F^-1) (closed form, computed here). The power is the work
 * rate of the nodal forces the velocities add: a stress that is not the
 * pull-back of eta D shows as a different power once rotated. */
static void test_objective_damping(void)
{
  const char *json =
      "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.08, 0.06]}, \"mesh\": {\"size_far\": 0.02},"
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"
      "  \"damping_coefficient\": 1e5}, \"run\": {\"end_time\": 1e-4}}";
  world w;
  CHECK(make_world(&w, json), "damped box world");
  fdem_sim *s = w.sim;
  const double F[9] = {1.02, 0.01, -0.004, 0.006, 0.99, 0.012, -0.003, 0.005, 1.015};
  const double Fd[9] = {3.0, -1.0, 2.0, 0.5, -2.0, 1.5, -1.0, 2.5, 1.0}; /* 1/s */
  /* Closed form: D = sym(Fd F^-1), power = V J eta D:D. */
  double J = F[0] * (F[4] * F[8] - F[5] * F[7]) - F[1] * (F[3] * F[8] - F[5] * F[6]) + F[2] * (F[3] * F[7] - F[4] * F[6]);
  double Fi[9] = {(F[4] * F[8] - F[5] * F[7]) / J, (F[2] * F[7] - F[1] * F[8]) / J, (F[1] * F[5] - F[2] * F[4]) / J,
                  (F[5] * F[6] - F[3] * F[8]) / J, (F[0] * F[8] - F[2] * F[6]) / J, (F[2] * F[3] - F[0] * F[5]) / J,
                  (F[3] * F[7] - F[4] * F[6]) / J, (F[1] * F[6] - F[0] * F[7]) / J, (F[0] * F[4] - F[1] * F[3]) / J};
  double L[9], dd = 0;
  matmul3(Fd, Fi, L);
  for (int r = 0; r < 3; r++)
    for (int q = 0; q < 3; q++) dd += 0.25 * (L[3 * r + q] + L[3 * q + r]) * (L[3 * r + q] + L[3 * q + r]);
  double want = 0.1 * 0.08 * 0.06 * J * 1e5 * dd;
  const double axis[3] = {0.48, -0.6, 0.64}; /* unit */
  const double angles[] = {0, 30, 60, 90, 180};
  double *f0 = malloc((size_t)(3 * s->n_nodes) * sizeof(double));
  for (int i = 0; i < 5; i++) {
    double R[9], RF[9], RFd[9], c[3] = {1.0, -0.4, 0.7};
    rotation(axis, angles[i] * M_PI / 180, R);
    matmul3(R, F, RF);
    matmul3(R, Fd, RFd);
    deform(s, RF, c);
    memset(s->vx, 0, (size_t)s->n_nodes * sizeof(double));
    memset(s->vy, 0, (size_t)s->n_nodes * sizeof(double));
    memset(s->vz, 0, (size_t)s->n_nodes * sizeof(double));
    solid_forces(s);
    for (int64_t n = 0; n < s->n_nodes; n++) node_force(s, n, &f0[3 * n]);
    for (int64_t n = 0; n < s->n_nodes; n++) {
      const fdem_model *m = s->model;
      double X[3] = {m->x0[n], m->y0[n], m->z0[n]};
      s->vx[n] = RFd[0] * X[0] + RFd[1] * X[1] + RFd[2] * X[2];
      s->vy[n] = RFd[3] * X[0] + RFd[4] * X[1] + RFd[5] * X[2];
      s->vz[n] = RFd[6] * X[0] + RFd[7] * X[1] + RFd[8] * X[2];
    }
    solid_forces(s);
    double power = 0, booked = 0;
    for (int64_t n = 0; n < s->n_nodes; n++) {
      double f[3];
      node_force(s, n, f);
      power -= (f[0] - f0[3 * n]) * s->vx[n] + (f[1] - f0[3 * n + 1]) * s->vy[n] + (f[2] - f0[3 * n + 2]) * s->vz[n];
    }
    for (int64_t t = 0; t < s->n_tets; t++) booked += s->tet_power[t];
    printf("rotated %3.0f deg: viscous power of the forces %.12g W, booked %.12g W, closed form %.12g W\n", angles[i],
           power, booked, want);
    CHECK_REL(power, want, 1e-12, "viscous power done by the forces");
    CHECK_REL(booked, want, 1e-12, "viscous power booked");
  }
  free(f0);
  free_world(&w);
}

/* A damped free body spinning rigidly keeps its angular momentum (the
 * viscous Cauchy stress is symmetric: no internal torque) and is not
 * damped (a rigid rotation has D = 0). The leapfrog update with the
 * effective mass m + dt d conserves sum m_eff x_n x v_{n+1/2} exactly for
 * torque-free forces, so round-off is the tolerance. */
static void test_spinning_body(void)
{
  const char *json =
      "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.08, 0.06]}, \"mesh\": {\"size_far\": 0.02},"
      " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"
      "  \"damping_ratio\": 0.5}, \"run\": {\"end_time\": 1}}";
  world w;
  CHECK(make_world(&w, json), "spinning world");
  fdem_sim *s = w.sim;
  const double omega[3] = {120, -60, 200}; /* rad/s */
  double ke0 = 0;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    double r[3] = {s->x[n], s->y[n], s->z[n]};
    s->vx[n] = omega[1] * r[2] - omega[2] * r[1];
    s->vy[n] = omega[2] * r[0] - omega[0] * r[2];
    s->vz[n] = omega[0] * r[1] - omega[1] * r[0];
    ke0 += 0.5 * s->mass_eff[n] * (s->vx[n] * s->vx[n] + s->vy[n] * s->vy[n] + s->vz[n] * s->vz[n]);
  }
  s->energy.initial = ke0; /* the spin is the initial state */
  double L0[3] = {0, 0, 0}, L1[3] = {0, 0, 0};
  for (int pass = 0; pass < 2; pass++) {
    double *Lp = pass ? L1 : L0;
    for (int64_t n = 0; n < s->n_nodes; n++) {
      double m = s->mass_eff[n];
      Lp[0] += m * (s->y[n] * s->vz[n] - s->z[n] * s->vy[n]);
      Lp[1] += m * (s->z[n] * s->vx[n] - s->x[n] * s->vz[n]);
      Lp[2] += m * (s->x[n] * s->vy[n] - s->y[n] * s->vx[n]);
    }
    if (pass == 0) {
      fdem_error err = {0};
      /* About 0.4 rad of rotation. */
      CHECK(fdem_sim_advance(s, 1500, NULL, &err) == FDEM_OK, "spin: %s", err.message);
    }
  }
  double Ln = sqrt(L0[0] * L0[0] + L0[1] * L0[1] + L0[2] * L0[2]);
  double dL = sqrt((L1[0] - L0[0]) * (L1[0] - L0[0]) + (L1[1] - L0[1]) * (L1[1] - L0[1]) + (L1[2] - L0[2]) * (L1[2] - L0[2]));
  printf("spinning body: %.0f degrees turned, |L| %.9g, change %.3g relative; damped %.3g J of %.3g J kinetic\n",
         1500 * s->dt * sqrt(omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]) * 180 / M_PI, Ln,
         dL / Ln, s->energy.damping, ke0);
  CHECK(dL < 1e-10 * Ln, "angular momentum changes by %.3g relative", dL / Ln);
  /* Centrifugal stretching rings elastically and that is damped (0.015 J
   * of 284 J measured); a damped rotation would lose most of its energy. */
  CHECK(s->energy.damping < 2e-4 * ke0, "the rigid rotation is damped: %.3g J of %.3g J", s->energy.damping, ke0);
  free_world(&w);
}

/* The viscous update with only the inertia stability needs
 * (damping.viscous_inertia "minimal", stable_step.c) stays stable where it
 * adds the least: heavy damping (the seed's literal viscosity, 4.3e6 Pa s,
 * and Munjiza's critical ratio 1) and little room left by the step (safety
 * 0.9). Every node starts with its own pseudo-random velocity, which
 * excites the highest mesh modes, the ones an unstable update amplifies;
 * after 4,000 steps the kinetic energy must have fallen, and no speed
 * grown. */
static void test_minimal_viscous_inertia(void)
{
  static const char *const dampings[] = {"\"damping_coefficient\": 4.3e6", "\"damping_ratio\": 1.0", "\"damping_ratio\": 0.05"};
  static const double safeties[] = {0.5, 0.9};
  for (int d = 0; d < 3; d++)
    for (int k = 0; k < 2; k++) {
      char json[2048];
      snprintf(json, sizeof json,
               "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.08, 0.06]}, \"mesh\": {\"size_far\": 0.02},"
               " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, %s},"
               " \"damping\": {\"viscous_inertia\": \"minimal\"},"
               " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_zmin\"}],"
               " \"run\": {\"end_time\": 1, \"safety_factor\": %g}}",
               dampings[d], safeties[k]);
      world w;
      if (!make_world(&w, json)) continue;
      fdem_sim *s = w.sim;
      uint64_t seed = 12345;
      double ke0 = 0, vmax0 = 0;
      for (int64_t n = 0; n < s->n_nodes; n++) {
        double v[3];
        for (int c = 0; c < 3; c++) {
          seed = seed * 6364136223846793005ull + 1442695040888963407ull;
          v[c] = (double)(seed >> 11) / 9007199254740992.0 * 2 - 1; /* [-1, 1) m/s */
        }
        s->vx[n] = v[0], s->vy[n] = v[1], s->vz[n] = v[2];
        ke0 += 0.5 * s->mass[n] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        /* Velocities set by hand: their kinetic energy (of the update's mass) is the initial energy. */
        s->energy.initial += 0.5 * s->mass_eff[n] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        vmax0 = fmax(vmax0, sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
      }
      fdem_error err = {0};
      int ok = fdem_sim_advance(s, 4000, NULL, &err) == FDEM_OK;
      if (!ok) fprintf(stderr, "advance: %s\n", err.message);
      double ke = 0, vmax = 0;
      for (int64_t n = 0; n < s->n_nodes; n++) {
        double v2 = s->vx[n] * s->vx[n] + s->vy[n] * s->vy[n] + s->vz[n] * s->vz[n];
        ke += 0.5 * s->mass[n] * v2, vmax = fmax(vmax, sqrt(v2));
      }
      printf("minimal viscous inertia, %s, safety %.1f: mass factor %.3g, kinetic energy %.3g -> %.3g J, largest speed "
             "%.3g -> %.3g m/s after 4000 steps\n",
             dampings[d], safeties[k], s->quality.damping_mass_factor, ke0, ke, vmax0, vmax);
      CHECK(ok && ke < ke0 && vmax < vmax0, "stable: the kinetic energy falls (%.3g -> %.3g J), no speed grows", ke0, ke);
      free_world(&w);
    }
}

int main(void)
{
  test_minimal_viscous_inertia();
  test_objective_damping();
  test_spinning_body();
  test_hydrostatic();
  test_bonded_cracks();
  test_patch();
  test_rotation();
  test_in_situ();
  test_determinism();
  return test_finish("test_solid");
}
