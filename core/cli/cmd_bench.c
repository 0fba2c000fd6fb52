/* fdem bench: speed of the time step on a scene's mesh (default: the seed
 * case), per phase and per thread count. Prints CSV rows and a JSON summary.
 * Speed targets live here, never in tests. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "cli.h"
#include "fdem/checkpoint.h"
#include "fdem/comm.h"
#include "fdem/mesh.h"
#include "fdem/sim.h"

void usage_bench(FILE *out)
{
  fprintf(out, "usage: fdem bench [SCENE.json] [--steps N] [--rounds R] [--threads LIST] [--insertion LIST]\n"
               "       fdem bench --from DIR [--steps N] [--rounds R] [--threads LIST]\n\n"
               "Times N steps (default 200) of the scene's model (default:\n"
               "api/examples/cavity_injection.json) for each thread count in LIST\n"
               "(default 1,2) and insertion mode in LIST (default initial,adaptive:\n"
               "breakable.insertion; adaptive starts with no element inserted, its\n"
               "best case), in R rounds (default 5) of N/R steps; each figure is\n"
               "the fastest round's, which filters out a busy or throttled machine.\n"
               "Every node starts moved by a small pseudo-random offset (a loaded\n"
               "state: every crack point opens and slides on its pre-peak branch).\n"
               "Prints one CSV row per mode and thread count:\n"
               "  threads,tets,nodes,steps,step_ms,tet_updates_per_s_per_core,node_updates_per_s_per_core,speedup,insertion,ranks\n"
               "(speedup against the first row; per core: over ranks x threads cores).\n"
               "Under mpirun (mpirun -np N fdem bench ...) the model is divided over the\n"
               "N ranks as fdem run divides it, and rank 0 prints its own phase times.\n"
               "then a JSON object with the rows, the phase split and peak memory per tet;\n"
               "node_phase_split times the node phase's force gather alone: the rest\n"
               "of the phase is the update (velocity, position, energies).\n"
               "--from DIR times the steps from a run's checkpoint instead (DIR/scene.json\n"
               "and DIR/checkpoint.bin, as fdem run --resume reads them): the state a run\n"
               "reached, cracks and all, in the scene's own insertion mode (the late phase\n"
               "of a run, which a fresh model does not show).\n");
}

static double peak_rss_bytes(void)
{
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return (double)ru.ru_maxrss * 1024.0;
}

int cmd_bench(int argc, char **argv)
{
  const int ranks = fdem_comm_size(), lead = fdem_comm_rank() == 0; /* under mpirun: rank 0 prints */
  const char *path = "api/examples/cavity_injection.json", *list = "1,2";
  const char *modes = "initial,adaptive";
  const char *from = NULL;
  char from_scene[1100], from_checkpoint[1100];
  int64_t steps = 200, rounds = 5, modes_given = 0;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--steps") && i + 1 < argc) steps = atoll(argv[++i]);
    else if (!strcmp(argv[i], "--threads") && i + 1 < argc) list = argv[++i];
    else if (!strcmp(argv[i], "--rounds") && i + 1 < argc) rounds = atoll(argv[++i]);
    else if (!strcmp(argv[i], "--insertion") && i + 1 < argc) modes = argv[++i], modes_given = 1;
    else if (!strcmp(argv[i], "--from") && i + 1 < argc) from = argv[++i];
    else if (argv[i][0] != '-') path = argv[i];
    else {
      usage_bench(stderr);
      return 1;
    }
  }
  int modes_ok = strlen(modes) > 0 && strlen(modes) < 64;
  for (const char *m = modes; modes_ok && *m; m += strcspn(m, ",") + (m[strcspn(m, ",")] == ',')) {
    size_t len = strcspn(m, ",");
    modes_ok = (len == 7 && !strncmp(m, "initial", 7)) || (len == 8 && !strncmp(m, "adaptive", 8));
  }
  if (!modes_ok) fprintf(stderr, "bench: --insertion takes a list of initial and adaptive, got \"%s\"\n", modes);
  if (steps <= 0 || rounds <= 0 || rounds > steps || !modes_ok) {
    usage_bench(stderr);
    return 1;
  }
  if (from && (modes_given || strcmp(path, "api/examples/cavity_injection.json"))) {
    fprintf(stderr, "bench: --from DIR takes the scene and its insertion mode from DIR\n");
    return 1;
  }
  if (from) {
    snprintf(from_scene, sizeof from_scene, "%s/scene.json", from);
    snprintf(from_checkpoint, sizeof from_checkpoint, "%s/checkpoint.bin", from);
    path = from_scene;
  }
  fdem_scene scene;
  int rc = cli_load_scene(path, &scene);
  if (rc) return rc;
  if (from) modes = scene.breakable.adaptive ? "adaptive" : "initial";
  scene.run.end_time = 1e30; /* run exactly `steps` steps */
  scene.run.history_interval = 1e30;
  scene.run.max_steps = 0;
  scene.run.stop_after_broken = 0, scene.run.stop_after_breakdown = 0; /* a checkpoint may be past them */
  fdem_error err = {0};
  fdem_mesh mesh = {0};
  fdem_model model = {0};
  fdem_status st = fdem_mesh_for_scene(&scene, &mesh, &err);
  if (st == FDEM_OK) st = fdem_model_build(&mesh, &scene, &model, &err);
  if (st != FDEM_OK) {
    fdem_mesh_free(&mesh);
    fprintf(stderr, "%s: %s\n", path, err.message);
    fdem_scene_free(&scene);
    return fdem_status_exit_code(st);
  }
  cJSON *out = cJSON_CreateObject(), *rows = cJSON_AddArrayToObject(out, "rows");
  cJSON_AddStringToObject(out, "scene", path);
  if (lead) printf("threads,tets,nodes,steps,step_ms,tet_updates_per_s_per_core,node_updates_per_s_per_core,speedup,insertion,ranks\n");
  double base_ms = 0;
  char buf[256], mode_buf[64];
  snprintf(mode_buf, sizeof mode_buf, "%s", modes);
  char *mode_save = NULL;
  for (char *mode = strtok_r(mode_buf, ",", &mode_save); mode && st == FDEM_OK; mode = strtok_r(NULL, ",", &mode_save)) {
  scene.breakable.adaptive = !strcmp(mode, "adaptive");
  /* The model again: adaptive insertion numbers the copies of a mesh node together (topology.c). */
  fdem_model_free(&model);
  memset(&model, 0, sizeof model);
  st = fdem_model_build(&mesh, &scene, &model, &err);
  if (st != FDEM_OK) {
    if (lead) fprintf(stderr, "%s: %s\n", path, err.message);
    break;
  }
  snprintf(buf, sizeof buf, "%s", list);
  char *save = NULL;
  for (char *tok = strtok_r(buf, ",", &save); tok && st == FDEM_OK; tok = strtok_r(NULL, ",", &save)) {
    int threads = atoi(tok);
    if (threads <= 0) continue;
#ifdef _OPENMP
    omp_set_num_threads(threads);
#endif
    fdem_sim *sim = NULL;
    st = fdem_sim_create(&scene, &model, &sim, &err);
    if (st == FDEM_OK) st = fdem_sim_distribute(sim, &err); /* under mpirun: this rank's share */
    unsigned char host[4096]; /* fdem run's marks, not used here */
    size_t host_len = 0;
    if (st == FDEM_OK && from) st = fdem_checkpoint_read(sim, from_checkpoint, host, sizeof host, &host_len, &err);
    else if (st == FDEM_OK) fdem_sim_perturb(sim, 0.3);
    if (st == FDEM_OK && from && !cJSON_GetObjectItem(out, "from_time")) { /* the state the steps start from */
      fdem_status_report r;
      fdem_sim_report(sim, &r);
      cJSON_AddNumberToObject(out, "from_time", r.time);
      cJSON_AddNumberToObject(out, "from_step", (double)r.step);
    }
    if (st == FDEM_OK) st = fdem_sim_advance(sim, 5, NULL, &err); /* warm caches and pages */
    double phase[FDEM_PHASE_COUNT], total = INFINITY;
    for (int p = 0; p < FDEM_PHASE_COUNT; p++) phase[p] = INFINITY;
    int64_t per_round = steps / rounds;
    for (int64_t k = 0; k < rounds && st == FDEM_OK; k++) {
      fdem_status_report r0, r1;
      fdem_sim_report(sim, &r0);
      st = fdem_sim_advance(sim, per_round, NULL, &err);
      fdem_sim_report(sim, &r1);
      double sum = 0;
      for (int p = 0; p < FDEM_PHASE_COUNT; p++) {
        double t = (r1.phase_seconds[p] - r0.phase_seconds[p]) / (double)per_round;
        sum += t;
        phase[p] = fmin(phase[p], t);
      }
      total = fmin(total, sum);
    }
    /* The node phase split: its gather alone, timed the same way (fastest
     * round), on the state the steps left. */
    double gather = INFINITY, checksum = 0;
    for (int64_t k = 0; k < rounds && st == FDEM_OK && ranks == 1; k++) { /* over ranks every node is not here */
      double t0 = fdem_now();
      for (int64_t i = 0; i < per_round; i++) checksum += fdem_sim_gather_only(sim);
      gather = fmin(gather, (fdem_now() - t0) / (double)per_round);
    }
    if (st != FDEM_OK) {
      if (lead) fprintf(stderr, "bench: %s\n", err.message);
      fdem_sim_destroy(sim);
      break;
    }
    double ms = 1e3 * total;
    if (base_ms == 0) base_ms = ms;
    const double cores = (double)threads * ranks;
    double tet_rate = (double)model.n_tets / phase[FDEM_PHASE_ELEMENTS] / cores;
    double node_rate = (double)model.n_nodes / phase[FDEM_PHASE_NODES] / cores;
    double crack_rate = (double)model.n_cracks / phase[FDEM_PHASE_CRACKS] / cores;
    if (lead)
      printf("%d,%lld,%lld,%lld,%.3f,%.4g,%.4g,%.3f,%s,%d\n", threads, (long long)model.n_tets, (long long)model.n_nodes,
             (long long)steps, ms, tet_rate, node_rate, base_ms / ms, mode, ranks);
    cJSON *row = cJSON_CreateObject();
    cJSON_AddNumberToObject(row, "threads", threads);
    cJSON_AddNumberToObject(row, "ranks", ranks);
    cJSON_AddStringToObject(row, "insertion", mode);
    cJSON_AddNumberToObject(row, "step_ms", ms);
    cJSON_AddNumberToObject(row, "tet_updates_per_s_per_core", tet_rate);
    cJSON_AddNumberToObject(row, "node_updates_per_s_per_core", node_rate);
    cJSON_AddNumberToObject(row, "crack_updates_per_s_per_core", crack_rate);
    cJSON_AddNumberToObject(row, "speedup", base_ms / ms);
    /* What the update (velocity, position, energies) adds to the pass. */
    double update = phase[FDEM_PHASE_NODES] - gather;
    cJSON *split = ranks == 1 ? cJSON_AddObjectToObject(row, "node_phase_split") : cJSON_CreateObject();
    cJSON_AddNumberToObject(split, "gather_ms", 1e3 * gather);
    cJSON_AddNumberToObject(split, "update_ms", 1e3 * update);
    cJSON_AddNumberToObject(split, "gather_nodes_per_s_per_core", (double)model.n_nodes / gather / threads);
    cJSON_AddNumberToObject(split, "update_nodes_per_s_per_core",
                            update > 0 ? (double)model.n_nodes / update / threads : 0);
    cJSON_AddBoolToObject(split, "checksum_finite", isfinite(checksum));
    if (ranks > 1) cJSON_Delete(split); /* the gather alone is timed on one process only */
    cJSON *ph = cJSON_AddObjectToObject(row, "phase_ms_per_step");
    for (int p = 0; p < FDEM_PHASE_COUNT; p++)
      cJSON_AddNumberToObject(ph, fdem_phase_name((fdem_phase)p), 1e3 * phase[p]);
    cJSON_AddItemToArray(rows, row);
    fdem_sim_destroy(sim);
  }
  }
  cJSON_AddNumberToObject(out, "tets", (double)model.n_tets);
  cJSON_AddNumberToObject(out, "crack_elements", (double)model.n_cracks);
  cJSON_AddNumberToObject(out, "steps_per_round", (double)(steps / rounds));
  cJSON_AddNumberToObject(out, "peak_rss_bytes", peak_rss_bytes());
  if (model.n_tets > 0) cJSON_AddNumberToObject(out, "peak_rss_bytes_per_tet", peak_rss_bytes() / (double)model.n_tets);
  char *text = cJSON_Print(out);
  if (lead) printf("%s\n", text);
  cJSON_free(text);
  cJSON_Delete(out);
  fdem_model_free(&model);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&scene);
  return fdem_status_exit_code(st);
}
