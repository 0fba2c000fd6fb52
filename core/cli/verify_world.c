/* What every verification case does the same way: build a world from scene
 * text, run it, and charge the run's cost to its row. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "verify.h"

/* `fdem verify --insertion adaptive`: every case's breakable region with
 * adaptive insertion (the harness runs one case at a time, in one thread of
 * control: a setting of the run, like its output folder). */
static int adaptive_insertion;

void verify_set_adaptive_insertion(int on) { adaptive_insertion = on; }

int verify_world_make(verify_world *w, const char *json, verify_row *row)
{
  return verify_world_make_edited(w, json, row, NULL);
}

typedef struct plain_edit {
  int (*edit)(fdem_mesh *mesh);
} plain_edit;

static int call_plain_edit(fdem_mesh *mesh, void *ctx) { return ((const plain_edit *)ctx)->edit(mesh); }

int verify_world_make_edited(verify_world *w, const char *json, verify_row *row, int (*edit)(fdem_mesh *mesh))
{
  plain_edit pe = {edit};
  return verify_world_make_with(w, json, row, edit ? call_plain_edit : NULL, &pe);
}

int verify_world_make_with(verify_world *w, const char *json, verify_row *row, int (*edit)(fdem_mesh *mesh, void *ctx),
                           void *ctx)
{
  fdem_diagnostics d = {0};
  fdem_error err = {0};
  memset(w, 0, sizeof *w);
  fdem_status st = fdem_scene_load(&w->scene, json, strlen(json), NULL, NULL, &d);
  if (st != FDEM_OK) {
    const char *why = d.count ? d.items[0].message : "invalid scene";
    snprintf(row->note, sizeof row->note, "scene: %.150s", why);
  } else {
    if (adaptive_insertion) w->scene.breakable.adaptive = 1;
    st = fdem_mesh_for_scene(&w->scene, &w->mesh, &err);
    if (st == FDEM_OK && edit && edit(&w->mesh, ctx)) st = fdem_fail(&err, FDEM_ERR_TOPOLOGY, "the mesh edit failed");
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

static double tet_volume6(const double *xyz, const int64_t *t)
{
  const double *a = xyz + 3 * t[0], *b = xyz + 3 * t[1], *c = xyz + 3 * t[2], *d = xyz + 3 * t[3];
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; k++) u[k] = b[k] - a[k], v[k] = c[k] - a[k], w[k] = d[k] - a[k];
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

int verify_flatten_one_tet(fdem_mesh *m)
{
  /* the node nearest the origin, and the first of its tets that flattens without inverting another */
  double best = INFINITY;
  int64_t node = -1;
  for (int64_t i = 0; i < m->n_nodes; i++) {
    const double *x = m->xyz + 3 * i;
    double d = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    if (d < best) best = d, node = i;
  }
  for (int64_t t = 0; t < m->n_tets; t++)
    for (int k = 0; k < 4; k++) {
      if (m->tets[4 * t + k] != node) continue;
      const double *p[3];
      for (int j = 0, n = 0; j < 4; j++)
        if (j != k) p[n++] = m->xyz + 3 * m->tets[4 * t + j];
      double u[3], v[3], nrm[3], dist = 0;
      for (int d = 0; d < 3; d++) u[d] = p[1][d] - p[0][d], v[d] = p[2][d] - p[0][d];
      nrm[0] = u[1] * v[2] - u[2] * v[1], nrm[1] = u[2] * v[0] - u[0] * v[2], nrm[2] = u[0] * v[1] - u[1] * v[0];
      double len = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
      double *x = m->xyz + 3 * node, save[3] = {x[0], x[1], x[2]};
      for (int d = 0; d < 3; d++) dist += (x[d] - p[0][d]) * nrm[d] / len;
      for (int d = 0; d < 3; d++) x[d] -= 0.99 * dist * nrm[d] / len;
      int inverted = 0;
      for (int64_t q = 0; q < m->n_tets; q++) inverted |= tet_volume6(m->xyz, m->tets + 4 * q) <= 0;
      if (!inverted) return 0;
      for (int d = 0; d < 3; d++) x[d] = save[d]; /* that way inverts a neighbour: try the next tet */
    }
  return -1;
}
