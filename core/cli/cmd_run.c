/* fdem run: one simulation from a scene file, without the daemon. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <signal.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "cli.h"
#include "fdem/checkpoint.h"
#include "fdem/mesh.h"
#include "fdem/results.h"
#include "fdem/sim.h"

void usage_run(FILE *out)
{
  fprintf(out, "usage: fdem run SCENE.json [--out DIR] [--threads N] [--quiet]\n"
               "       fdem run --resume DIR [--threads N] [--quiet]\n\n"
               "Runs the scene to its end time. Writes DIR/history.csv (one row per history\n"
               "interval: time, dt, energies, broken crack elements by mode, reaction forces\n"
               "per constrained surface), DIR/events.csv (one row per crack element that\n"
               "breaks: time, element, centroid, area, mode, energy), DIR/results.h5 and\n"
               "DIR/results.xmf (mesh and snapshots every output interval, for ParaView) and\n"
               "DIR/summary.json, and prints the summary on stdout. DIR defaults to out/NAME.\n"
               "With each snapshot it writes DIR/checkpoint.bin; --resume DIR continues from\n"
               "it (scene from DIR/scene.json) and ends with the same results, bit for bit,\n"
               "as a run never stopped.\n"
               "Progress goes to stderr: a bar on a terminal, plain lines otherwise.\n"
               "SIGINT or SIGTERM stops the run at the next progress check; the summary then says\n"
               "\"dismissed\" and every history row written so far is kept.\n"
               "exit: 0 done, 2 invalid scene or mesh, 3 numerical failure, 4 I/O error, 6 stopped.\n");
}

/* Set by SIGINT/SIGTERM: the progress hook then cancels the run, which ends
 * with a summary saying so (a signal handler may only set a flag). */
static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
  (void)sig;
  stop_requested = 1;
}

/* What the CLI stores with each checkpoint: where its outputs stood. */
typedef struct output_marks {
  int64_t history_bytes, events_bytes, events_written;
  fdem_results_counts results;
  double max_balance_error;
} output_marks;

typedef struct run_ctx {
  FILE *history, *events;
  fdem_results *results;
  fdem_error results_err;
  char checkpoint_path[1200];
  int64_t events_written;
  int tty, quiet;
  int header_done;
  double max_balance_error;
} run_ctx;

static void write_history_header(run_ctx *c, const fdem_status_report *r)
{
  fprintf(c->history, "step,time,dt,kinetic,strain,external_work,damping,fracture,balance_error,broken_I,broken_II,broken_mixed,pressure,volume,mass,wet_cracks");
  for (int i = 0; i < r->n_reactions; i++)
    fprintf(c->history, ",reaction_%s_x,reaction_%s_y,reaction_%s_z", r->reactions[i].surface,
            r->reactions[i].surface, r->reactions[i].surface);
  fputc('\n', c->history);
  c->header_done = 1;
}

static int on_history(const fdem_sim *sim, const fdem_status_report *r, void *user)
{
  (void)sim;
  run_ctx *c = user;
  if (c->results && fdem_results_history(c->results, r, &c->results_err) != FDEM_OK) return 1;
  if (!c->header_done) write_history_header(c, r);
  const fdem_energy *e = &r->energy;
  fprintf(c->history, "%lld,%.9g,%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.3g,%lld,%lld,%lld", (long long)r->step, r->time, r->dt,
          e->kinetic, e->strain, e->external_work, e->damping, e->fracture, e->balance_error, (long long)r->broken[0],
          (long long)r->broken[1], (long long)r->broken[2]);
  fprintf(c->history, ",%.9g,%.9g,%.9g,%lld", r->pressure, r->volume, r->mass, (long long)r->wet_cracks);
  for (int i = 0; i < r->n_reactions; i++)
    fprintf(c->history, ",%.9g,%.9g,%.9g", r->reactions[i].force[0], r->reactions[i].force[1], r->reactions[i].force[2]);
  fputc('\n', c->history);
  fflush(c->history); /* a killed run keeps every row it wrote */
  if (r->step > 0 && e->balance_error > c->max_balance_error) c->max_balance_error = e->balance_error;
  for (; c->events_written < r->n_events; c->events_written++) {
    const fdem_fracture_event *ev = &r->events[c->events_written];
    fprintf(c->events, "%.9g,%lld,%lld,%.9g,%.9g,%.9g,%.6g,%s,%.6g\n", ev->time, (long long)ev->step,
            (long long)ev->element, ev->centroid[0], ev->centroid[1], ev->centroid[2], ev->area,
            fdem_fracture_mode_name(ev->mode), ev->energy);
  }
  fflush(c->events);
  return ferror(c->history) || ferror(c->events);
}

/* A snapshot, then a checkpoint that knows how far every output got. */
static int on_snapshot(const fdem_sim *sim, const fdem_status_report *r, void *user)
{
  (void)r;
  run_ctx *c = user;
  if (!c->results || fdem_results_snapshot(c->results, sim, &c->results_err) != FDEM_OK) return 1;
  output_marks mk = {.history_bytes = ftell(c->history), .events_bytes = ftell(c->events),
                     .events_written = c->events_written, .max_balance_error = c->max_balance_error};
  fdem_results_get_counts(c->results, &mk.results);
  return fdem_checkpoint_write(sim, c->checkpoint_path, &mk, sizeof mk, &c->results_err) != FDEM_OK;
}

/* Cuts a text output back to the length it had at the checkpoint. */
static FILE *reopen_at(const char *path, int64_t bytes)
{
  if (truncate(path, (off_t)bytes) != 0) return NULL;
  FILE *f = fopen(path, "a");
  return f;
}

static int on_progress(const fdem_sim *sim, const fdem_status_report *r, void *user)
{
  (void)sim;
  run_ctx *c = user;
  if (stop_requested) return 1;
  if (c->quiet) return 0;
  double frac = r->end_time > 0 ? r->time / r->end_time : 0;
  double eta = frac > 0 ? r->wall_seconds * (1 - frac) / frac : 0;
  if (c->tty) {
    char bar[31];
    int fill = (int)(frac * 30);
    for (int i = 0; i < 30; i++) bar[i] = i < fill ? '#' : '.';
    bar[30] = 0;
    fprintf(stderr, "\r[%s] %5.1f%%  t=%.4g s  step %lld  ETA %.0f s   ", bar, 100 * frac, r->time,
            (long long)r->step, eta);
  } else {
    fprintf(stderr, "progress %.1f%% t=%.6g s step %lld wall %.1f s eta %.0f s energy_error %.2g\n", 100 * frac,
            r->time, (long long)r->step, r->wall_seconds, eta, r->energy.balance_error);
  }
  fflush(stderr);
  return 0;
}

static int make_dirs(const char *path)
{
  char buf[1024];
  snprintf(buf, sizeof buf, "%s", path);
  for (char *p = buf + 1; *p; p++)
    if (*p == '/') {
      *p = 0;
      if (mkdir(buf, 0755) && errno != EEXIST) return -1;
      *p = '/';
    }
  return mkdir(buf, 0755) && errno != EEXIST ? -1 : 0;
}

static cJSON *mesh_json(const fdem_model *m, const fdem_mesh_stats *st)
{
  cJSON *o = cJSON_CreateObject();
  cJSON_AddNumberToObject(o, "nodes", (double)st->nodes);
  cJSON_AddNumberToObject(o, "tets", (double)st->tets);
  cJSON_AddNumberToObject(o, "crack_elements", (double)st->crack_elements);
  cJSON_AddNumberToObject(o, "boundary_faces", (double)st->boundary_faces);
  cJSON *sf = cJSON_AddObjectToObject(o, "surface_faces");
  for (int s = 0; s < m->n_surfaces; s++)
    cJSON_AddNumberToObject(sf, m->surface_names[s], (double)(m->surface_offset[s + 1] - m->surface_offset[s]));
  cJSON_AddNumberToObject(o, "breakable_fraction", st->breakable_fraction);
  cJSON_AddNumberToObject(o, "size_min", st->size_min);
  cJSON_AddNumberToObject(o, "size_max", st->size_max);
  cJSON_AddNumberToObject(o, "min_dihedral_deg", st->min_dihedral_deg);
  cJSON_AddNumberToObject(o, "volume", st->volume);
  cJSON_AddNumberToObject(o, "mesh_seconds", st->mesh_seconds);
  return o;
}

static int write_atomically(const char *dir, const char *name, const char *text)
{
  char tmp[1200], path[1200];
  snprintf(tmp, sizeof tmp, "%s/.%s.tmp", dir, name);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(tmp, "w");
  if (!f) return -1;
  int bad = fputs(text, f) < 0 || fputc('\n', f) == EOF;
  bad |= fclose(f) != 0;
  if (bad || rename(tmp, path) != 0) {
    unlink(tmp);
    return -1;
  }
  return 0;
}

int cmd_run(int argc, char **argv)
{
  const char *scene_path = NULL, *out_dir = NULL, *resume = NULL;
  int threads = 0, quiet = 0;
  char resume_scene[1200];
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--out") && i + 1 < argc) out_dir = argv[++i];
    else if (!strcmp(argv[i], "--resume") && i + 1 < argc) resume = argv[++i];
    else if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--quiet")) quiet = 1;
    else if (!scene_path && argv[i][0] != '-') scene_path = argv[i];
    else {
      usage_run(stderr);
      return 1;
    }
  }
  if (resume) {
    if (scene_path || out_dir) {
      fprintf(stderr, "fdem run: --resume DIR takes the scene and the output folder from DIR\n");
      return 1;
    }
    snprintf(resume_scene, sizeof resume_scene, "%s/scene.json", resume);
    scene_path = resume_scene;
    out_dir = resume;
  }
  if (!scene_path || threads < 0) {
    usage_run(stderr);
    return 1;
  }
#ifdef _OPENMP
  if (threads > 0) omp_set_num_threads(threads);
  threads = omp_get_max_threads();
#else
  threads = 1;
#endif
  fdem_scene scene;
  int rc = cli_load_scene(scene_path, &scene);
  if (rc) return rc;
  char dir[1024];
  if (out_dir) snprintf(dir, sizeof dir, "%s", out_dir);
  else snprintf(dir, sizeof dir, "out/%s", scene.name);
  if (make_dirs(dir)) {
    fprintf(stderr, "%s: cannot create output directory: %s\n", dir, strerror(errno));
    fdem_scene_free(&scene);
    return 4;
  }
  char hist_path[1200], ev_path[1200];
  snprintf(hist_path, sizeof hist_path, "%s/history.csv", dir);
  snprintf(ev_path, sizeof ev_path, "%s/events.csv", dir);
  run_ctx ctx = {.tty = isatty(2), .quiet = quiet};
  snprintf(ctx.checkpoint_path, sizeof ctx.checkpoint_path, "%s/checkpoint.bin", dir);
  if (!resume) {
    /* The scene as given travels with its results, for --resume and for the record. */
    if (write_atomically(dir, "scene.json", scene.source_json) != 0) {
      fprintf(stderr, "%s/scene.json: cannot write: %s\n", dir, strerror(errno));
      fdem_scene_free(&scene);
      return 4;
    }
    ctx.history = fopen(hist_path, "w");
    ctx.events = fopen(ev_path, "w");
    if (ctx.events) fprintf(ctx.events, "time,step,element,x,y,z,area,mode,energy\n");
  } /* a resumed run reopens them at the checkpoint's lengths, below */
  if (!resume && (!ctx.history || !ctx.events)) {
    fprintf(stderr, "%s: %s\n", ctx.history ? ev_path : hist_path, strerror(errno));
    if (ctx.history) fclose(ctx.history);
    if (ctx.events) fclose(ctx.events);
    fdem_scene_free(&scene);
    return 4;
  }

  fdem_error err = {0};
  fdem_mesh mesh = {0};
  fdem_model model = {0};
  fdem_sim *sim = NULL;
  fdem_mesh_stats stats = {0};
  fdem_status st = fdem_mesh_for_scene(&scene, &mesh, &err);
  if (st == FDEM_OK) st = fdem_model_build(&mesh, &scene, &model, &err);
  if (st == FDEM_OK) {
    fdem_model_stats(&model, &mesh, &stats);
    fdem_mesh_free(&mesh); /* the model holds all the run needs */
    st = fdem_sim_create(&scene, &model, &sim, &err);
  }
  if (st == FDEM_OK && !quiet) {
    fdem_status_report r0;
    fdem_sim_report(sim, &r0);
    fprintf(stderr, "fdem run: %lld tets, %lld nodes, %lld crack elements; dt = %.4g s (%s limit, element %lld); %d threads\n",
            (long long)stats.tets, (long long)stats.nodes, (long long)stats.crack_elements, r0.dt,
            fdem_dt_limit_name(r0.dt_limit), (long long)r0.dt_limit_element, threads);
    if (r0.cracks_oversized)
      fprintf(stderr, "fdem run: note: %lld crack elements are larger than 3 G_Ic p_f / (4 f_t^2) and will break "
                      "brittly, dissipating more than G_Ic; refine the mesh there\n", (long long)r0.cracks_oversized);
  }
  if (st == FDEM_OK && !resume) {
    st = fdem_results_create(dir, sim, &ctx.results, &err);
    if (st == FDEM_OK) st = fdem_results_scene(ctx.results, scene.source_json, &err);
  } else if (st == FDEM_OK) {
    output_marks mk;
    size_t got = 0;
    st = fdem_checkpoint_read(sim, ctx.checkpoint_path, &mk, sizeof mk, &got, &err);
    if (st == FDEM_OK && got != sizeof mk) st = fdem_fail(&err, FDEM_ERR_IO, "%s: not written by fdem run", ctx.checkpoint_path);
    if (st == FDEM_OK) {
      ctx.history = reopen_at(hist_path, mk.history_bytes);
      ctx.events = reopen_at(ev_path, mk.events_bytes);
      ctx.events_written = mk.events_written;
      ctx.header_done = 1;
      ctx.max_balance_error = mk.max_balance_error;
      if (!ctx.history || !ctx.events) st = fdem_fail(&err, FDEM_ERR_IO, "%s: cannot rewind the CSV outputs", dir);
    }
    if (st == FDEM_OK) st = fdem_results_reopen(dir, sim, &mk.results, &ctx.results, &err);
    if (st == FDEM_OK && !quiet) {
      fdem_status_report r1;
      fdem_sim_report(sim, &r1);
      fprintf(stderr, "fdem run: resuming %s at step %lld, t = %.6g s\n", dir, (long long)r1.step, r1.time);
    }
  }
  fdem_hooks hooks = {.user = &ctx, .history = on_history, .snapshot = on_snapshot, .progress = on_progress,
                      .progress_seconds = ctx.tty ? 0.25 : (quiet ? 0.5 : 5.0)};
  struct sigaction sa = {.sa_handler = on_signal};
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  if (st == FDEM_OK) st = fdem_sim_run(sim, &hooks, &err);
  if (ctx.tty && !quiet) fputc('\n', stderr);
  if (st == FDEM_ERR_IO && ctx.results_err.status != FDEM_OK) err = ctx.results_err;
  fdem_error close_err = {0};
  if (fdem_results_close(ctx.results, &close_err) != FDEM_OK && st == FDEM_OK) {
    st = FDEM_ERR_IO;
    err = close_err;
  }
  int io_bad = 0;
  if (ctx.history) io_bad |= ferror(ctx.history) != 0 || fclose(ctx.history) != 0;
  if (ctx.events) io_bad |= ferror(ctx.events) != 0 || fclose(ctx.events) != 0;

  cJSON *sum = cJSON_CreateObject();
  cJSON_AddStringToObject(sum, "status", st == FDEM_OK ? "successful" : st == FDEM_ERR_CANCELLED ? "dismissed" : "failed");
  if (st != FDEM_OK) cJSON_AddStringToObject(sum, "message", err.message);
  cJSON_AddStringToObject(sum, "scene", scene.name);
  cJSON_AddStringToObject(sum, "version", FDEM_VERSION);
  if (sim) {
    fdem_status_report r;
    fdem_sim_report(sim, &r);
    cJSON_AddNumberToObject(sum, "steps", (double)r.step);
    cJSON_AddNumberToObject(sum, "sim_time", r.time);
    cJSON_AddNumberToObject(sum, "wall_time", r.wall_seconds);
    cJSON_AddNumberToObject(sum, "dt", r.dt);
    cJSON_AddStringToObject(sum, "dt_limit", fdem_dt_limit_name(r.dt_limit));
    cJSON_AddNumberToObject(sum, "dt_limit_element", (double)r.dt_limit_element);
    cJSON_AddNumberToObject(sum, "energy_balance_error", r.energy.balance_error);
    cJSON_AddNumberToObject(sum, "energy_balance_error_max", ctx.max_balance_error);
    cJSON *en = cJSON_AddObjectToObject(sum, "energy");
    cJSON_AddNumberToObject(en, "kinetic", r.energy.kinetic);
    cJSON_AddNumberToObject(en, "strain", r.energy.strain);
    cJSON_AddNumberToObject(en, "external_work", r.energy.external_work);
    cJSON_AddNumberToObject(en, "damping", r.energy.damping);
    cJSON_AddNumberToObject(en, "fracture", r.energy.fracture);
    cJSON_AddNumberToObject(en, "initial", r.energy.initial);
    cJSON_AddNumberToObject(sum, "crack_elements_oversized", (double)r.cracks_oversized);
    if (r.fluid_active) {
      /* NaN is not JSON: a breakdown that has not happened is null. */
      if (isnan(r.breakdown_pressure)) {
        cJSON_AddNullToObject(sum, "breakdown_pressure");
        cJSON_AddNullToObject(sum, "breakdown_time");
      } else {
        cJSON_AddNumberToObject(sum, "breakdown_pressure", r.breakdown_pressure);
        cJSON_AddNumberToObject(sum, "breakdown_time", r.breakdown_time);
      }
      cJSON_AddNumberToObject(sum, "max_pressure", r.max_pressure);
      cJSON_AddNumberToObject(sum, "final_pressure", r.pressure);
      cJSON_AddNumberToObject(sum, "final_volume", r.volume);
      cJSON_AddNumberToObject(sum, "wet_crack_elements", (double)r.wet_cracks);
    }
    cJSON *br = cJSON_AddObjectToObject(sum, "broken");
    cJSON_AddNumberToObject(br, "mode_I", (double)r.broken[0]);
    cJSON_AddNumberToObject(br, "mode_II", (double)r.broken[1]);
    cJSON_AddNumberToObject(br, "mixed", (double)r.broken[2]);
    cJSON *ph = cJSON_AddObjectToObject(sum, "phase_seconds");
    for (int p = 0; p < FDEM_PHASE_COUNT; p++) cJSON_AddNumberToObject(ph, fdem_phase_name((fdem_phase)p), r.phase_seconds[p]);
    cJSON_AddNumberToObject(sum, "threads", threads);
    double updates = (double)r.step * (double)stats.tets;
    cJSON_AddNumberToObject(sum, "tet_updates_per_second",
                            r.phase_seconds[FDEM_PHASE_ELEMENTS] > 0 ? updates / r.phase_seconds[FDEM_PHASE_ELEMENTS] : 0);
  }
  if (model.n_tets) cJSON_AddItemToObject(sum, "mesh", mesh_json(&model, &stats));
  char *text = cJSON_Print(sum);
  printf("%s\n", text);
  if (write_atomically(dir, "summary.json", text) != 0 || io_bad) {
    fprintf(stderr, "%s: cannot write results: %s\n", dir, strerror(errno));
    if (st == FDEM_OK) st = FDEM_ERR_IO;
  }
  if (st != FDEM_OK) fprintf(stderr, "fdem run: %s: %s\n", fdem_status_text(st), err.message);
  cJSON_free(text);
  cJSON_Delete(sum);
  fdem_sim_destroy(sim);
  fdem_model_free(&model);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&scene);
  return fdem_status_exit_code(st);
}
