/* What every verification case does the same way: build a world from scene
 * text, run it, and charge the run's cost to its row. */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "verify.h"

int verify_world_make(verify_world *w, const char *json, verify_row *row)
{
  return verify_world_make_edited(w, json, row, NULL);
}

int verify_world_make_edited(verify_world *w, const char *json, verify_row *row, int (*edit)(fdem_mesh *mesh))
{
  fdem_diagnostics d = {0};
  fdem_error err = {0};
  memset(w, 0, sizeof *w);
  fdem_status st = fdem_scene_load(&w->scene, json, strlen(json), NULL, NULL, &d);
  if (st != FDEM_OK) {
    const char *why = d.count ? d.items[0].message : "invalid scene";
    snprintf(row->note, sizeof row->note, "scene: %.150s", why);
  } else {
    st = fdem_mesh_for_scene(&w->scene, &w->mesh, &err);
    if (st == FDEM_OK && edit && edit(&w->mesh)) st = fdem_fail(&err, FDEM_ERR_TOPOLOGY, "the mesh edit failed");
    if (st == FDEM_OK) st = fdem_model_build(&w->mesh, &w->scene, &w->model, &err);
    if (st == FDEM_OK) st = fdem_sim_create(&w->scene, &w->model, &w->sim, &err);
    if (st != FDEM_OK) snprintf(row->note, sizeof row->note, "%.150s", err.message);
  }
  fdem_diagnostics_free(&d);
  if (st == FDEM_OK) return 0;
  row->failed = 1;
  verify_world_free(w);
  return -1;
}

void verify_world_free(verify_world *w)
{
  fdem_sim_destroy(w->sim);
  fdem_model_free(&w->model);
  fdem_mesh_free(&w->mesh);
  fdem_scene_free(&w->scene);
  memset(w, 0, sizeof *w);
}

void verify_clock_start(double clocks[2])
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  clocks[0] = fdem_now();
  clocks[1] = (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void verify_row_cost(verify_row *row, const verify_world *w, const double clocks[2])
{
  double now[2];
  verify_clock_start(now);
  row->wall = now[0] - clocks[0];
  row->cpu = now[1] - clocks[1];
  if (!w->sim) return;
  fdem_status_report r;
  fdem_sim_report(w->sim, &r);
  row->tets = w->model.n_tets;
  row->cracks = w->model.n_cracks;
  row->steps = r.step;
  row->dt = r.dt;
}

int verify_world_run(verify_world *w, verify_row *row)
{
  fdem_error err = {0};
  if (fdem_sim_run(w->sim, NULL, &err) == FDEM_OK) return 0;
  snprintf(row->note, sizeof row->note, "%.150s", err.message);
  row->failed = 1;
  return -1;
}
