/* A scene, its mesh, model and simulation, built from JSON text in one call. */
#ifndef FDEM_TEST_WORLD_H
#define FDEM_TEST_WORLD_H

#include <stdio.h>
#include <string.h>

#include "fdem/sim.h"

typedef struct {
  fdem_scene scene;
  fdem_mesh mesh;
  fdem_model model;
  fdem_sim *sim;
} world;

static inline int make_world(world *w, const char *json)
{
  fdem_diagnostics d = {0};
  fdem_error err = {0};
  memset(w, 0, sizeof *w);
  int ok = fdem_scene_load(&w->scene, json, strlen(json), NULL, NULL, &d) == FDEM_OK &&
           fdem_mesh_for_scene(&w->scene, &w->mesh, &err) == FDEM_OK &&
           fdem_model_build(&w->mesh, &w->scene, &w->model, &err) == FDEM_OK &&
           fdem_sim_create(&w->scene, &w->model, &w->sim, &err) == FDEM_OK;
  if (!ok) {
    fdem_diagnostics_print(&d, stderr);
    fprintf(stderr, "%s\n", err.message);
  }
  fdem_diagnostics_free(&d);
  return ok;
}

static inline void free_world(world *w)
{
  fdem_sim_destroy(w->sim);
  fdem_model_free(&w->model);
  fdem_mesh_free(&w->mesh);
  fdem_scene_free(&w->scene);
}

#endif
