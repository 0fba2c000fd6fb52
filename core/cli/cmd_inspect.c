/* fdem inspect DIR: what a run's folder holds, as JSON. */
#include <cjson/cJSON.h>
#include <hdf5.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

void usage_inspect(FILE *out)
{
  fprintf(out, "usage: fdem inspect DIR\n\n"
               "Prints what a run's output folder holds, as JSON: the files and their sizes, the\n"
               "results.h5 mesh sizes, its snapshots (index, time, step, broken faces), history\n"
               "rows, fracture events, whether a checkpoint exists, and the summary's status.\n"
               "exit: 0 ok, 4 no readable results.h5 in DIR.\n");
}

static int64_t dim0(hid_t f, const char *path)
{
  if (H5Lexists(f, path, H5P_DEFAULT) <= 0) return -1;
  hid_t ds = H5Dopen2(f, path, H5P_DEFAULT);
  hid_t sp = H5Dget_space(ds);
  hsize_t d[2] = {0, 0};
  H5Sget_simple_extent_dims(sp, d, NULL);
  H5Sclose(sp);
  H5Dclose(ds);
  return (int64_t)d[0];
}

int cmd_inspect(int argc, char **argv)
{
  if (argc != 1) {
    usage_inspect(stderr);
    return 1;
  }
  const char *dir = argv[0];
  cJSON *o = cJSON_CreateObject();
  cJSON_AddStringToObject(o, "dir", dir);
  cJSON *files = cJSON_AddObjectToObject(o, "files");
  const char *names[] = {"summary.json", "history.csv", "events.csv", "results.h5", "results.xmf", "scene.json", "checkpoint.bin"};
  for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
    char p[1200];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, names[i]);
    if (stat(p, &st) == 0) cJSON_AddNumberToObject(files, names[i], (double)st.st_size);
  }
  char h5[1200];
  snprintf(h5, sizeof h5, "%s/results.h5", dir);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  hid_t f = H5Fopen(h5, H5F_ACC_RDONLY, H5P_DEFAULT);
  int rc = 0;
  if (f < 0) {
    fprintf(stderr, "%s: no readable results file\n", h5);
    rc = 4;
  } else {
    cJSON *mesh = cJSON_AddObjectToObject(o, "mesh");
    cJSON_AddNumberToObject(mesh, "nodes", (double)dim0(f, "/mesh/nodes"));
    cJSON_AddNumberToObject(mesh, "tets", (double)dim0(f, "/mesh/tets"));
    cJSON_AddNumberToObject(mesh, "crack_elements", (double)dim0(f, "/mesh/crack_faces"));
    cJSON_AddNumberToObject(o, "history_rows", (double)dim0(f, "/history"));
    cJSON_AddNumberToObject(o, "events", (double)dim0(f, "/events"));
    cJSON *snaps = cJSON_AddArrayToObject(o, "snapshots");
    for (int i = 0;; i++) {
      char g[64];
      snprintf(g, sizeof g, "/snapshots/%06d", i);
      if (H5Lexists(f, g, H5P_DEFAULT) <= 0) break;
      hid_t gr = H5Gopen2(f, g, H5P_DEFAULT);
      double t = 0;
      int64_t step = 0;
      hid_t a = H5Aopen(gr, "time", H5P_DEFAULT);
      if (a >= 0) H5Aread(a, H5T_NATIVE_DOUBLE, &t), H5Aclose(a);
      a = H5Aopen(gr, "step", H5P_DEFAULT);
      if (a >= 0) H5Aread(a, H5T_NATIVE_INT64, &step), H5Aclose(a);
      H5Gclose(gr);
      char bf[96];
      snprintf(bf, sizeof bf, "%s/broken_faces", g);
      cJSON *s = cJSON_CreateObject();
      cJSON_AddNumberToObject(s, "index", i);
      cJSON_AddNumberToObject(s, "time", t);
      cJSON_AddNumberToObject(s, "step", (double)step);
      cJSON_AddNumberToObject(s, "broken_faces", (double)dim0(f, bf));
      cJSON_AddItemToArray(snaps, s);
    }
    H5Fclose(f);
  }
  char sp[1200];
  snprintf(sp, sizeof sp, "%s/summary.json", dir);
  FILE *sf = fopen(sp, "r");
  if (sf) {
    char buf[65536];
    size_t n = fread(buf, 1, sizeof buf - 1, sf);
    buf[n] = 0;
    fclose(sf);
    cJSON *sum = cJSON_Parse(buf);
    cJSON *status = cJSON_GetObjectItemCaseSensitive(sum, "status");
    cJSON_AddStringToObject(o, "status", cJSON_IsString(status) ? status->valuestring : "unknown");
    cJSON_Delete(sum);
  } else {
    cJSON_AddStringToObject(o, "status", files && cJSON_GetObjectItem(files, "checkpoint.bin") ? "interrupted (resumable)" : "incomplete");
  }
  char *text = cJSON_Print(o);
  printf("%s\n", text);
  cJSON_free(text);
  cJSON_Delete(o);
  return rc;
}
