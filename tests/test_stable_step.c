/* The stable time step holds: the real stability threshold of the explicit
 * update, found by bisection on the safety factor, lies at or above the
 * largest factor a scene may ask for (1).
 *
 * Each trial starts from small pseudo-random velocities (every mode
 * excited, the crack elements stay on their elastic branch), runs undamped
 * and calls the factor unstable when the mechanical energy grows tenfold.
 * The central difference scheme is stable while omega_max dt <= 2, so a
 * single regular tetrahedron, whose largest frequency the element bound
 * attains, has its threshold at 1: the bound is safe and not loose. */
#include "fdem/sim.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

#define STEPS 3000

#define MATERIAL                                                                                      \
  " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": %s,"                  \
  "  \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"                     \
  "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"         \
  "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": %s},"

/* One regular tetrahedron of edge 10 mm, as a mesh. */
static void regular_tet(fdem_mesh *m)
{
  memset(m, 0, sizeof *m);
  static const double p[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  double a = 0.01 / (2 * sqrt(2.0));
  m->n_nodes = 4;
  m->xyz = malloc(12 * sizeof(double));
  for (int k = 0; k < 4; k++)
    for (int d = 0; d < 3; d++) m->xyz[3 * k + d] = a * p[k][d];
  m->n_tets = 1;
  m->tets = malloc(4 * sizeof(int64_t));
  m->tet_volume = malloc(sizeof(int32_t));
  int64_t order[4] = {0, 1, 2, 3};
  /* positive orientation */
  double u[3], v[3], w[3];
  for (int d = 0; d < 3; d++)
    u[d] = m->xyz[3 + d] - m->xyz[d], v[d] = m->xyz[6 + d] - m->xyz[d], w[d] = m->xyz[9 + d] - m->xyz[d];
  double vol = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
  if (vol < 0) order[1] = 2, order[2] = 1;
  memcpy(m->tets, order, sizeof order);
  m->tet_volume[0] = -1;
}

/* 1 when the run at this safety factor stays bounded. */
static int stable_at(const char *json, int single_tet, double factor)
{
  world w;
  fdem_mesh mesh;
  if (single_tet) regular_tet(&mesh);
  if (!make_world_with_mesh(&w, json, single_tet ? &mesh : NULL)) return -1;
  fdem_sim *s = w.sim;
  s->dt = factor * s->dt_stable;
  for (int64_t n = 0; n < s->n_nodes; n++) s->inv_mass_eff[n] = 1 / s->mass[n], s->mass_eff[n] = s->mass[n];
  uint64_t h = 0x2545F4914F6CDD1Du;
  double e0 = 0;
  double *v[3] = {s->vx, s->vy, s->vz};
  for (int64_t n = 0; n < s->n_nodes; n++)
    for (int d = 0; d < 3; d++) {
      h ^= h << 13, h ^= h >> 7, h ^= h << 17;
      v[d][n] = 1e-4 * ((double)(h >> 11) * 0x1p-52 - 1.0); /* m/s: strains ~1e-8 */
      e0 += 0.5 * s->mass[n] * v[d][n] * v[d][n];
    }
  s->energy.initial = e0;
  fdem_error err = {0};
  int ok = 1;
  for (int i = 0; i < STEPS / 100 && ok; i++) {
    ok = fdem_sim_advance(s, 100, NULL, &err) == FDEM_OK;
    ok = ok && s->energy.kinetic + s->energy.strain < 10 * e0;
  }
  free_world(&w);
  return ok;
}

/* Bisection for the threshold in [lo, hi]: lo stable, hi not. */
static double threshold(const char *json, int single_tet, double lo, double hi)
{
  if (stable_at(json, single_tet, lo) != 1 || stable_at(json, single_tet, hi) != 0) return NAN;
  while (hi - lo > 2e-3 * lo) {
    double mid = 0.5 * (lo + hi);
    if (stable_at(json, single_tet, mid) == 1) lo = mid;
    else hi = mid;
  }
  return lo;
}

static void scene(char *buf, size_t cap, const char *geometry, const char *nu, const char *pf, const char *extra)
{
  char mat[1024];
  snprintf(mat, sizeof mat, MATERIAL, nu, pf);
  snprintf(buf, cap, "{%s %s %s \"run\": {\"end_time\": 1}}", geometry, mat, extra);
}

int main(void)
{
  char json[4096];
  const char *nus[] = {"0.27", "0.45"};
  for (int i = 0; i < 2; i++) {
    /* The box is a placeholder: the mesh is the single tetrahedron. */
    scene(json, sizeof json, "\"geometry\": {\"type\": \"box\", \"size\": [0.01, 0.01, 0.01]}, \"mesh\": {\"size_far\": 0.01},", nus[i], "100e9", "");
    double t = threshold(json, 1, 0.5, 2.0);
    printf("regular tetrahedron, nu = %s: unstable above safety factor %.4f\n", nus[i], t);
    /* Tight: the regular tet's breathing mode attains the bound. */
    CHECK(t >= 0.999 && t < 1.01, "regular tet threshold %.4f, want 1 (the bound attained)", t);
  }
  /* Every tet detached, crack penalties 10 E between them: the crack and
   * element limits combine; the threshold must lie above 1. */
  scene(json, sizeof json,
        "\"geometry\": {\"type\": \"box\", \"size\": [0.04, 0.03, 0.03]}, \"mesh\": {\"size_far\": 0.012},", "0.27",
        "100e9", "\"breakable\": {\"type\": \"all\"},");
  double t = threshold(json, 0, 0.5, 4.0);
  printf("detached box (crack elements, p_f = 10 E): unstable above safety factor %.4f\n", t);
  CHECK(t >= 1, "detached mesh threshold %.4f below the largest allowed factor 1", t);
  /* A plain continuum of shared nodes and nearly incompressible rock. */
  scene(json, sizeof json,
        "\"geometry\": {\"type\": \"box\", \"size\": [0.04, 0.03, 0.03]}, \"mesh\": {\"size_far\": 0.008},", "0.45",
        "100e9", "");
  t = threshold(json, 0, 0.5, 8.0);
  printf("continuum box, nu = 0.45: unstable above safety factor %.4f\n", t);
  CHECK(t >= 1, "continuum threshold %.4f below the largest allowed factor 1", t);
  return test_finish("test_stable_step");
}
