/* Benchmark (not a test): cost of the contact broad phase against the number
 * of free faces. An all-breakable box is meshed at three sizes, every crack
 * element is broken (every face free), and contact_search() is timed (best
 * of 5). Linear cost means a flat time per face across the sizes.
 *   build/tests/bench_contact_search      (figures in docs/contact.md) */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fdem/mesh.h"
#include "sim_internal.h"
#include "test_world.h"

int main(void)
{
  const double sizes[] = {0.02, 0.0125, 0.008};
  double first_ns = 0;
  printf("size_far_m,tets,free_faces,contactors,pairs,search_ms,ns_per_face,ratio_to_first\n");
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
    double best = INFINITY;
    for (int rep = 0; rep < 5; rep++) {
      fdem_error err = {0};
      double t0 = fdem_now();
      if (contact_search(s, &err) != FDEM_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
      }
      best = fmin(best, fdem_now() - t0);
    }
    const contact_state *c = &s->contact;
    double ns = 1e9 * best / (double)c->n_active;
    if (i == 0) first_ns = ns;
    printf("%g,%lld,%lld,%lld,%lld,%.3f,%.1f,%.2f\n", sizes[i], (long long)s->n_tets, (long long)c->n_active,
           (long long)c->n_contactors, (long long)c->n_pairs, 1e3 * best, ns, ns / first_ns);
    free_world(&w);
  }
  return 0;
}
