/* Benchmark (not a test): cost of the contact broad phase against the number
 * of free faces. An all-breakable box is meshed at three sizes, every crack
 * element is broken (every face free), and contact_search() is timed (best
 * of 5). Linear cost means a flat time per face across the sizes.
 * With a scene file, the search on that scene's mesh with 0, 500 and 2000
 * broken crack elements (those nearest the origin): what a search costs
 * when a large mesh has few free faces, as in a fracturing run.
 *   build/tests/bench_contact_search [SCENE.json]   (figures in docs/contact.md) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdem/mesh.h"
#include "sim_internal.h"
#include "test_world.h"

/* Best time (s) of `reps` calls: a full search (how = -1) or a contact
 * step with (1) or without (0) a re-search; negative on failure. */
static double best_of(fdem_sim *s, int how, int reps)
{
  double best = INFINITY;
  for (int rep = 0; rep < reps; rep++) {
    fdem_error err = {0};
    double t0 = fdem_now();
    fdem_status st = how < 0 ? contact_search(s, &err) : contact_step(s, how, &err);
    if (st != FDEM_OK) return fprintf(stderr, "%s\n", err.message), -1;
    best = fmin(best, fdem_now() - t0);
  }
  return best;
}

static int cmp_dist(const void *a, const void *b)
{
  const double *x = a, *y = b;
  return (x[0] > y[0]) - (x[0] < y[0]);
}

/* Best of 5 searches after breaking the `count` crack elements nearest the origin. */
static int scene_searches(const char *path)
{
  FILE *f = fopen(path, "rb");
  if (!f) return perror(path), 1;
  static char json[1 << 20];
  size_t len = fread(json, 1, sizeof json - 1, f);
  fclose(f);
  json[len] = 0;
  world w;
  if (!make_world(&w, json)) return 1;
  fdem_sim *s = w.sim;
  const fdem_model *m = &w.model;
  double *order = malloc((size_t)s->n_cracks * 2 * sizeof(double));
  for (int64_t c = 0; c < s->n_cracks; c++) {
    double r2 = 0;
    for (int k = 0; k < 3; k++) {
      int64_t n = m->cracks[c].node[0][k];
      r2 += m->x0[n] * m->x0[n] + m->y0[n] * m->y0[n] + m->z0[n] * m->z0[n];
    }
    order[2 * c] = r2, order[2 * c + 1] = (double)c;
  }
  qsort(order, (size_t)s->n_cracks, 2 * sizeof(double), cmp_dist);
  printf("scene,tets,nodes,broken,free_faces,pairs,search_ms,step_with_search_ms,step_ms\n");
  const int64_t counts[] = {0, 500, 2000};
  for (int i = 0; i < 3; i++) {
    for (int64_t j = 0; j < counts[i] && j < s->n_cracks; j++) s->crack_state[(int64_t)order[2 * j + 1]] = CRACK_BROKEN;
    /* A full search; a step with new breaks (the step adds the new faces to
     * the free set, then re-searches it); a step without a search. */
    double best = best_of(s, -1, 5), with = best_of(s, 1, 5), step = best_of(s, 0, 20);
    if (best < 0 || with < 0 || step < 0) return 1;
    printf("%s,%lld,%lld,%lld,%lld,%lld,%.3f,%.3f,%.3f\n", path, (long long)s->n_tets, (long long)s->n_nodes,
           (long long)counts[i], (long long)s->contact.n_active, (long long)s->contact.n_pairs, 1e3 * best, 1e3 * with,
           1e3 * step);
  }
  free(order);
  free_world(&w);
  return 0;
}

int main(int argc, char **argv)
{
  if (argc > 1) return scene_searches(argv[1]);
  const double sizes[] = {0.02, 0.0125, 0.008};
  double first_ns = 0;
  printf("size_far_m,tets,free_faces,contactors,pairs,search_ms,ns_per_face,ratio_to_first,step_with_search_ms\n");
  for (int i = 0; i < 3; i++) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"geometry\": {\"type\": \"box\", \"size\": [0.1, 0.1, 0.1]}, \"mesh\": {\"size_far\": %g},"
             " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"
             "  \"tensile_strength\": 0.5e6, \"cohesion\": 2e6, \"mode_I_fracture_energy\": 0.1,"
             "  \"mode_II_fracture_energy\": 1, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"
             "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
             " \"breakable\": {\"type\": \"all\"}, \"run\": {\"end_time\": 1}}", sizes[i]);
    world w;
    if (!make_world(&w, json)) return 1;
    fdem_sim *s = w.sim;
    for (int64_t c = 0; c < s->n_cracks; c++) s->crack_state[c] = CRACK_BROKEN;
    double best = best_of(s, -1, 5), with = best_of(s, 1, 5); /* full search; a step's re-search */
    if (best < 0 || with < 0) return 1;
    const contact_state *c = &s->contact;
    double ns = 1e9 * best / (double)c->n_active;
    if (i == 0) first_ns = ns;
    printf("%g,%lld,%lld,%lld,%lld,%.3f,%.1f,%.2f,%.3f\n", sizes[i], (long long)s->n_tets, (long long)c->n_active,
           (long long)c->n_contactors, (long long)c->n_pairs, 1e3 * best, ns, ns / first_ns, 1e3 * with);
    free_world(&w);
  }
  return 0;
}
