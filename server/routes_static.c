/* Health, shipped examples, the API documents and the dashboard files. */
#include <dirent.h>
#include <stdlib.h>
#include <string.h>

#include "http.h"

enum MHD_Result handle_health(const request *rq)
{
  jobs_stats s;
  jobs_get_stats(rq->app->jobs, &s);
  cJSON *o = cJSON_CreateObject();
  /* degraded: a finished job cannot be committed (the store refuses
   * writes, e.g. a full disk); its worker retries until it can. */
  cJSON_AddStringToObject(o, "status", jobs_stopping(rq->app->jobs) ? "stopping" : s.store_trouble ? "degraded" : "ok");
  cJSON_AddStringToObject(o, "store", s.store_trouble ? "cannot write: jobs wait to commit their results" : "ok");
  cJSON_AddStringToObject(o, "version", FDEM_VERSION);
  cJSON *w = cJSON_AddObjectToObject(o, "workers");
  cJSON_AddNumberToObject(w, "busy", s.busy);
  cJSON_AddNumberToObject(w, "total", s.workers);
  cJSON_AddNumberToObject(w, "threads_per_job", rq->app->cfg->threads_per_job);
  cJSON *q = cJSON_AddObjectToObject(o, "queue");
  cJSON_AddNumberToObject(q, "length", s.queued);
  cJSON_AddNumberToObject(q, "max", s.queue_max);
  cJSON_AddBoolToObject(o, "auth", rq->app->cfg->token[0] != 0);
  return respond_json(rq, 200, o);
}

/* Names served from disk: letters, digits, '-', '_', '.', and '/' between
 * parts; no part may start with a dot (so no "..", no hidden files). */
static int safe_relative_path(const char *p)
{
  if (!*p || *p == '/' || strlen(p) > 200) return 0;
  int part_start = 1;
  for (; *p; p++) {
    char c = *p;
    if (part_start && (c == '.' || c == '/')) return 0;
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.' || c == '/'))
      return 0;
    part_start = c == '/';
  }
  return !part_start;
}

static const char *type_of(const char *name)
{
  const char *dot = strrchr(name, '.');
  static const char *map[][2] = {{".html", "text/html; charset=utf-8"}, {".js", "text/javascript"},
                                 {".mjs", "text/javascript"},           {".css", "text/css"},
                                 {".json", "application/json"},        {".yaml", "application/yaml"},
                                 {".svg", "image/svg+xml"},             {".png", "image/png"}};
  for (size_t i = 0; dot && i < sizeof map / sizeof map[0]; i++)
    if (!strcmp(dot, map[i][0])) return map[i][1];
  return "application/octet-stream";
}

static enum MHD_Result not_found(const request *rq)
{
  return respond_problem(rq, 404, "not-found", "Not found", "no such resource; the API is described at /api/v1/openapi.yaml", NULL);
}

enum MHD_Result handle_examples(const request *rq, const char *name)
{
  char dir[1200];
  snprintf(dir, sizeof dir, "%s/api/examples", rq->app->cfg->share_dir);
  if (name) {
    char file[1400];
    if (!safe_relative_path(name) || strchr(name, '/')) return not_found(rq);
    size_t n = strlen(name);
    snprintf(file, sizeof file, "%s/%s%s", dir, name, n > 5 && !strcmp(name + n - 5, ".json") ? "" : ".json");
    return respond_file(rq, file, "application/json", NULL, -1);
  }
  DIR *d = opendir(dir);
  cJSON *o = cJSON_CreateObject(), *arr = cJSON_AddArrayToObject(o, "examples");
  struct dirent *e;
  while (d && (e = readdir(d))) {
    size_t n = strlen(e->d_name);
    if (n < 6 || strcmp(e->d_name + n - 5, ".json") || e->d_name[0] == '.') continue;
    cJSON *x = cJSON_CreateObject();
    char nm[256], href[320];
    snprintf(nm, sizeof nm, "%.*s", (int)(n - 5), e->d_name);
    snprintf(href, sizeof href, "/api/v1/examples/%s", nm);
    cJSON_AddStringToObject(x, "name", nm);
    cJSON_AddStringToObject(x, "href", href);
    cJSON_AddItemToArray(arr, x);
  }
  if (d) closedir(d);
  return respond_json(rq, 200, o);
}

/* The browser libraries npm put in web/node_modules, each under its own
 * prefix; `rel` (after "vendor/") has passed safe_relative_path. */
static enum MHD_Result vendor_file(const request *rq, const char *rel)
{
  static const char *map[][2] = {{"three/addons/", "three/examples/jsm/"}, /* before three/ */
                                 {"three/", "three/build/"},
                                 {"uplot/", "uplot/dist/"}};
  for (size_t i = 0; i < sizeof map / sizeof map[0]; i++) {
    size_t n = strlen(map[i][0]);
    if (strncmp(rel, map[i][0], n) || !rel[n]) continue;
    char file[1400];
    snprintf(file, sizeof file, "%s/web/node_modules/%s%s", rq->app->cfg->share_dir, map[i][1], rel + n);
    return respond_file(rq, file, type_of(rel), NULL, -1);
  }
  return not_found(rq);
}

enum MHD_Result handle_static(const request *rq)
{
  const char *share = rq->app->cfg->share_dir;
  char file[1400];
  if (!strcmp(rq->path, "/api/v1/openapi.yaml")) {
    snprintf(file, sizeof file, "%s/api/openapi.yaml", share);
    return respond_file(rq, file, "application/yaml", NULL, -1);
  }
  if (!strcmp(rq->path, "/api/v1/scene.schema.json")) {
    snprintf(file, sizeof file, "%s/api/scene.schema.json", share);
    return respond_file(rq, file, "application/schema+json", NULL, -1);
  }
  const char *rel = rq->path[0] == '/' ? rq->path + 1 : rq->path;
  /* The dashboard's own pages: it routes them in the browser, so a job's
   * link survives a reload. */
  if (!*rel || !strncmp(rel, "jobs/", 5) || !strcmp(rel, "compare") || !strcmp(rel, "compare/")) rel = "index.html";
  if (!safe_relative_path(rel)) return not_found(rq);
  if (!strncmp(rel, "vendor/", 7)) return vendor_file(rq, rel + 7);
  /* What npm installed is reachable only through /vendor/. */
  if (!strcmp(rel, "node_modules") || !strncmp(rel, "node_modules/", 13)) return not_found(rq);
  snprintf(file, sizeof file, "%s/web/%s", share, rel);
  return respond_file(rq, file, type_of(rel), NULL, -1);
}
