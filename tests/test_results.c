/* results.h5 / results.xmf: the documented datasets and shapes read back
 * through the HDF5 C API, and every DataItem of the .xmf exists in the .h5. */
#include <hdf5.h>

#include "fdem/results.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

typedef struct {
  fdem_results *res;
} ctx;

static int on_history(const fdem_sim *s, const fdem_status_report *r, void *u)
{
  (void)s;
  fdem_error e = {0};
  return fdem_results_history(((ctx *)u)->res, r, &e) != FDEM_OK;
}

static int on_snapshot(const fdem_sim *s, const fdem_status_report *r, void *u)
{
  (void)r;
  fdem_error e = {0};
  return fdem_results_snapshot(((ctx *)u)->res, s, &e) != FDEM_OK;
}

static int dims_of(hid_t f, const char *path, hsize_t d[2])
{
  d[0] = d[1] = 0;
  if (H5Lexists(f, path, H5P_DEFAULT) <= 0) return -1;
  hid_t ds = H5Dopen2(f, path, H5P_DEFAULT);
  hid_t sp = H5Dget_space(ds);
  int n = H5Sget_simple_extent_dims(sp, d, NULL);
  H5Sclose(sp);
  H5Dclose(ds);
  return n;
}

/* Does every intermediate link of an absolute path exist? */
static int path_exists(hid_t f, const char *path)
{
  char buf[512];
  snprintf(buf, sizeof buf, "%s", path);
  for (char *p = buf + 1; *p; p++)
    if (*p == '/') {
      *p = 0;
      if (H5Lexists(f, buf, H5P_DEFAULT) <= 0) return 0;
      *p = '/';
    }
  return H5Lexists(f, buf, H5P_DEFAULT) > 0;
}

int main(void)
{
  const char *json = TEST_PULLED_BAR_SCENE("\"end_time\": 1e-4, \"history_interval\": 5e-6, \"output_interval\": 2.5e-5");
  world w;
  CHECK(make_world(&w, json), "world");
  fdem_error err = {0};
  ctx c = {0};
  CHECK(fdem_results_create(".", w.sim, &c.res, &err) == FDEM_OK, "create: %s", err.message);
  /* A scene past HDF5's 64 KiB attribute limit (trailing blanks are still JSON). */
  size_t big_len = strlen(json) + 100000;
  char *big = malloc(big_len + 1);
  memset(big, ' ', big_len);
  memcpy(big, json, strlen(json));
  big[big_len] = 0;
  CHECK(fdem_results_scene(c.res, big, &err) == FDEM_OK, "a 100 KB scene is stored: %s", err.message);
  fdem_hooks h = {.user = &c, .history = on_history, .snapshot = on_snapshot};
  CHECK(fdem_sim_run(w.sim, &h, &err) == FDEM_OK, "run: %s", err.message);
  CHECK(fdem_results_close(c.res, &err) == FDEM_OK, "close: %s", err.message);
  int64_t n = w.sim->n_nodes, t = w.sim->n_tets, nc = w.sim->n_cracks, ne = w.sim->n_events;

  hid_t f = H5Fopen("results.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(f >= 0, "results.h5 opens");
  {
    hid_t sd = H5Dopen2(f, "/scene", H5P_DEFAULT), ty = sd >= 0 ? H5Dget_type(sd) : -1;
    size_t sz = ty >= 0 ? H5Tget_size(ty) : 0;
    char *back = calloc(sz + 1, 1);
    CHECK(sd >= 0 && sz == big_len + 1 && H5Dread(sd, ty, H5S_ALL, H5S_ALL, H5P_DEFAULT, back) >= 0 && !strcmp(back, big),
          "/scene reads back as written (%zu bytes)", sz);
    free(back);
    if (ty >= 0) H5Tclose(ty);
    if (sd >= 0) H5Dclose(sd);
    free(big);
  }
  hsize_t d[2];
  CHECK(dims_of(f, "/mesh/nodes", d) == 2 && d[0] == (hsize_t)n && d[1] == 3, "/mesh/nodes %llu x %llu", (unsigned long long)d[0], (unsigned long long)d[1]);
  CHECK(dims_of(f, "/mesh/tets", d) == 2 && d[0] == (hsize_t)t && d[1] == 4, "/mesh/tets");
  CHECK(dims_of(f, "/mesh/crack_faces", d) == 2 && d[0] == (hsize_t)nc && d[1] == 3, "/mesh/crack_faces");
  CHECK(dims_of(f, "/mesh/surfaces/box_xmin", d) == 2 && d[1] == 3 && d[0] > 0, "/mesh/surfaces/box_xmin");
  /* 0, 2.5e-5, 5e-5, 7.5e-5, 1e-4: five snapshots; 21 history rows. */
  int64_t snaps = 0;
  hid_t a = H5Aopen(f, "snapshots", H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_INT64, &snaps);
  H5Aclose(a);
  CHECK(snaps == 5, "snapshots: %lld, want 5", (long long)snaps);
  CHECK(dims_of(f, "/history", d) == 2 && d[0] == 21 && d[1] == 19, "/history %llu rows", (unsigned long long)d[0]);
  CHECK(dims_of(f, "/events", d) == 2 && d[0] == (hsize_t)ne && d[1] == 9, "/events %llu rows vs %lld events",
        (unsigned long long)d[0], (long long)ne);
  CHECK(ne > 0, "the bar broke (events to store)");
  CHECK(dims_of(f, "/snapshots/000004/positions", d) == 2 && d[0] == (hsize_t)n, "last snapshot positions");
  CHECK(dims_of(f, "/snapshots/000004/broken_faces", d) >= 1 && d[0] == (hsize_t)ne, "broken faces of the last snapshot");
  /* The last snapshot's positions are the final state. */
  double *pos = malloc((size_t)(3 * n) * sizeof(double));
  hid_t ds = H5Dopen2(f, "/snapshots/000004/positions", H5P_DEFAULT);
  H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, pos);
  H5Dclose(ds);
  int same = 1;
  for (int64_t i = 0; i < n; i++) same &= pos[3 * i] == w.sim->x[i] && pos[3 * i + 2] == w.sim->z[i];
  CHECK(same, "snapshot positions are the final positions, bit for bit");
  free(pos);

  /* Every DataItem path in the .xmf exists in the .h5. */
  FILE *x = fopen("results.xmf", "r");
  CHECK(x != NULL, "results.xmf exists");
  char line[1024];
  int items = 0, missing = 0, grids = 0;
  while (x && fgets(line, sizeof line, x)) {
    char *p = strstr(line, "results.h5:");
    if (strstr(line, "<Time ")) grids++;
    if (!p) continue;
    p += strlen("results.h5:");
    char *end = strchr(p, '<');
    if (end) *end = 0;
    items++;
    if (!path_exists(f, p)) {
      missing++;
      fprintf(stderr, "missing: %s\n", p);
    }
  }
  if (x) fclose(x);
  CHECK(items > 0 && missing == 0, "xmf: %d data items, %d missing", items, missing);
  CHECK(grids >= 5, "xmf: %d timed grids", grids);
  H5Fclose(f);
  free_world(&w);

  /* An unwritable folder is an I/O error with a message, not a crash. */
  world w2;
  CHECK(make_world(&w2, json), "world 2");
  fdem_results *r2 = NULL;
  fdem_error e2 = {0};
  CHECK(fdem_results_create("/proc/does-not-exist", w2.sim, &r2, &e2) == FDEM_ERR_IO && strstr(e2.message, "results.h5"),
        "unwritable folder: %s", e2.message);
  free_world(&w2);
  return test_finish("test_results");
}
