/* Small scenes built in code for tests. */
#ifndef FDEM_TEST_SCENES_H
#define FDEM_TEST_SCENES_H

#include <stdio.h>
#include <string.h>

#include "fdem/scene.h"

/* A 0.2 m box around a sphere (or cylinder) cavity, with the given mesh sizes
 * and breakable region JSON (e.g. "{\"type\": \"all\"}"). extra: further
 * top-level members, "" for none (must start with a comma when given). */
static inline fdem_status test_scene_cavity(fdem_scene *s, const char *shape, double near, double far,
                                            const char *breakable, const char *extra)
{
  char text[4096];
  int cyl = shape[0] == 'c';
  snprintf(text, sizeof text,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.2, 0.2, 0.2],"
           " \"cavity\": {\"shape\": \"%s\", \"radius\": 0.03 %s}},"
           " \"mesh\": {\"size_near\": %g, \"size_far\": %g, \"grading_end\": 0.06},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27,"
           "  \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
           "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"
           "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
           " \"breakable\": %s, \"run\": {\"end_time\": 1e-4} %s}",
           shape, cyl ? ", \"length\": 0.08" : "", near, far, breakable, extra);
  fdem_diagnostics d = {0};
  fdem_status st = fdem_scene_load(s, text, strlen(text), NULL, NULL, &d);
  if (st != FDEM_OK) fdem_diagnostics_print(&d, stderr);
  fdem_diagnostics_free(&d);
  return st;
}

#endif
