/* Scene helpers shared inside the core. */
#ifndef FDEM_SCENE_INTERNAL_H
#define FDEM_SCENE_INTERNAL_H

#include <stddef.h>

#include "fdem/scene.h"

/* Names of the surfaces and volumes that generated geometries define. */
extern const char *const fdem_generated_surface_names[];
extern const int fdem_generated_surface_count;
#define FDEM_GENERATED_VOLUME_NAME "rock"

/* Signed distance from p to the cavity of a box_with_cavity geometry
 * (negative inside the cavity). */
double scene_cavity_distance(const fdem_geometry *g, const double p[3]);
/* Half extent of the cavity along axis k; whether a box face cuts it. */
double scene_cavity_half_extent(const fdem_geometry *g, int k);
int scene_cavity_is_open(const fdem_geometry *g);

/* Element size the mesh sizing asks for at distance d from the cavity. */
double scene_mesh_size_at(const fdem_mesh_params *m, double d);

/* For generated geometries, every surface or volume name used by the scene
 * must be one the builder defines; msh files are checked once read. */
void scene_check_surface_names(const fdem_scene *s, fdem_diagnostics *diag);

/* Reads a whole file (at most max_bytes) into a NUL-terminated buffer. */
int scene_read_file(const char *path, size_t max_bytes, char **text, size_t *len, fdem_diagnostics *diag);

#endif
