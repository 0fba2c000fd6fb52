/* fdem run: one simulation from a scene file, without the daemon. */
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
#include "fdem/mesh.h"
#include "fdem/run.h"

void usage_run(FILE *out)
{
  fprintf(out, "usage: fdem run SCENE.json [--out DIR] [--threads N] [--wait S] [--quiet]\n"
               "       fdem run --resume DIR [--threads N] [--wait S] [--quiet]\n\n"
               "Runs the scene to its end time. Writes DIR/history.csv (one row per history\n"
               "interval: time, dt, energies, broken crack elements by mode, reaction forces\n"
               "per constrained surface), DIR/events.csv (one row per crack element that\n"
               "breaks: time, element, centroid, area, mode, energy), DIR/results.h5 and\n"
               "DIR/results.xmf (mesh and snapshots every output interval, for ParaView) and\n"
               "DIR/summary.json, and prints the summary on stdout. DIR defaults to out/NAME.\n"
               "With each snapshot it writes DIR/checkpoint.bin; --resume DIR continues from\n"
               "it (scene from DIR/scene.json) and ends with the same results, bit for bit,\n"
               "as a run never stopped.\n"
               "One process writes DIR at a time (it holds DIR/run.lock): while another does,\n"
               "the run waits up to --wait seconds (default 10: a killed run may still be\n"
               "exiting; SIGINT or SIGTERM gives up), then stops with an I/O error before it\n"
               "touches a file.\n"
               "Started by mpirun (mpirun -np N fdem run ...), one run over N ranks, each of\n"
               "--threads threads; rank 0 writes DIR as one process would (every scene but\n"
               "adaptive insertion; docs/scaling.md).\n"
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

typedef struct cli_run {
  int tty, quiet, threads;
} cli_run;

static void on_started(const fdem_run_start *s, void *user)
{
  cli_run *c = user;
  if (c->quiet) return;
  const fdem_status_report *r0 = &s->initial;
  if (s->resumed) fprintf(stderr, "fdem run: resuming at step %lld, t = %.6g s\n", (long long)r0->step, r0->time);
  fprintf(stderr, "fdem run: %lld tets, %lld nodes, %lld crack elements; dt = %.4g s (%s limit, element %lld); %d threads\n",
          (long long)s->mesh.tets, (long long)s->mesh.nodes, (long long)s->mesh.crack_elements, r0->dt,
          fdem_dt_limit_name(r0->dt_limit), (long long)r0->dt_limit_element, c->threads);
  if (r0->cracks_oversized)
    fprintf(stderr, "fdem run: note: %lld crack elements are larger than 3 G_Ic p_f / (4 f_t^2) and will break "
                    "brittly, dissipating more than G_Ic; refine the mesh there\n", (long long)r0->cracks_oversized);
}

static int on_progress(const fdem_status_report *r, void *user)
{
  cli_run *c = user;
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

int cmd_run(int argc, char **argv)
{
  const char *scene_path = NULL, *out_dir = NULL, *resume = NULL;
  int threads = 0, quiet = 0;
  double wait_seconds = 10;
  char resume_scene[1200];
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--out") && i + 1 < argc) out_dir = argv[++i];
    else if (!strcmp(argv[i], "--resume") && i + 1 < argc) resume = argv[++i];
    else if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--wait") && i + 1 < argc) {
      char *end;
      wait_seconds = strtod(argv[++i], &end);
      if (end == argv[i] || *end || !(wait_seconds >= 0 && wait_seconds <= 86400)) {
        fprintf(stderr, "fdem run: --wait: '%s' is not a number of seconds from 0 to 86400\n", argv[i]);
        return 1;
      }
    }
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
  cli_run ctx = {.tty = isatty(2), .quiet = quiet, .threads = threads};
  fdem_scene scene = {0};
  char dir[1024];
  if (!resume) {
    int rc = cli_load_scene(scene_path, &scene);
    if (rc) return rc;
    if (out_dir) snprintf(dir, sizeof dir, "%s", out_dir);
    else snprintf(dir, sizeof dir, "out/%s", scene.name);
  } else {
    snprintf(dir, sizeof dir, "%s", resume);
  }
  struct sigaction sa = {.sa_handler = on_signal};
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  fdem_run_observer obs = {.user = &ctx, .started = on_started, .progress = on_progress,
                           .progress_seconds = ctx.tty ? 0.25 : (quiet ? 0.5 : 5.0)};
  fdem_run_options opt = {.dir = dir, .resume = resume != NULL, .lock_wait_seconds = wait_seconds,
                          .stop = &stop_requested};
  fdem_error err = {0};
  char *summary = NULL;
  fdem_status st = fdem_run(resume ? NULL : &scene, &opt, &obs, &summary, &err);
  if (ctx.tty && !quiet) fputc('\n', stderr);
  if (summary) printf("%s\n", summary);
  if (st != FDEM_OK) fprintf(stderr, "fdem run: %s: %s\n", fdem_status_text(st), err.message);
  free(summary);
  fdem_scene_free(&scene);
  return fdem_status_exit_code(st);
}
