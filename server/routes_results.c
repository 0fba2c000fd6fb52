/* /jobs/{id}/history, /events, /results[/{name}]: what a job produced. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "http.h"
#include "text_buf.h"
#include "job_store.h"

static const char *HISTORY_COLUMNS[] = {"idx", "step", "time", "dt", "pressure", "volume", "mass", "kinetic", "strain",
                                        "external_work", "damping", "fracture", "balance_error", "broken_I",
                                        "broken_II", "broken_mixed", "wet_cracks", "contact", "contacts",
                                        "crack_elements"};
#define N_HISTORY_COLUMNS 20

enum MHD_Result store_unavailable(const request *rq)
{
  return respond_problem(rq, 503, "store-unavailable", "Job store unavailable", "the database could not be reached; see the daemon's log", NULL);
}

sqlite3 *open_job(const request *rq, const char *id, int with_scene, job_row *row, enum MHD_Result *res)
{
  sqlite3 *db = store_acquire(rq->app->store);
  job_row tmp;
  int found = db ? job_store_get(db, id, with_scene, row ? row : &tmp) : -1;
  if (found == 0) {
    if (!row) job_row_free(&tmp);
    return db;
  }
  store_release(rq->app->store, db);
  *res = found == 1 ? respond_problem(rq, 404, "no-such-job", "No such job", "there is no job with this id", NULL)
                    : store_unavailable(rq);
  return NULL;
}

static int wants_csv(const request *rq)
{
  const char *acc = header(rq, "Accept");
  const char *fmt = query_text(rq, "format");
  return (fmt && !strcmp(fmt, "csv")) || (acc && strstr(acc, "text/csv"));
}

enum MHD_Result handle_job_history(const request *rq, const char *id)
{
  enum MHD_Result res;
  double since = -1;
  long every = 1, after = -1, limit = 100000; /* pages: ask again with after = the last idx while count == limit */
  if (query_double(rq, "since", 0, 1e30, &since, &res) || query_int(rq, "every", 1, 1000000000L, &every, &res) ||
      query_int(rq, "after", -1, 1L << 40, &after, &res) || query_int(rq, "limit", 1, 1000000, &limit, &res))
    return res;
  sqlite3 *db = open_job(rq, id, 0, NULL, &res);
  if (!db) return res;
  sqlite3_stmt *st = store_prepare(db, "SELECT idx, step, time, dt, pressure, volume, mass, kinetic, strain, external_work,"
                                       " damping, fracture, balance_error, broken_I, broken_II, broken_mixed, wet_cracks, contact, contacts,"
                                       " crack_elements FROM history WHERE job = ?1 AND time > ?2 AND idx % ?3 = 0 AND idx > ?4"
                                       " ORDER BY idx LIMIT ?5");
  if (!st) {
    store_release(rq->app->store, db);
    return store_unavailable(rq);
  }
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  sqlite3_bind_double(st, 2, since);
  sqlite3_bind_int64(st, 3, every);
  sqlite3_bind_int64(st, 4, after);
  sqlite3_bind_int64(st, 5, limit);
  int csv = wants_csv(rq);
  text_buf b = {0};
  cJSON *doc = NULL, *cols[N_HISTORY_COLUMNS];
  if (csv) {
    for (int k = 0; k < N_HISTORY_COLUMNS; k++) tb_printf(&b, "%s%s", k ? "," : "", HISTORY_COLUMNS[k]);
    tb_printf(&b, "\n");
  } else {
    doc = cJSON_CreateObject();
    cJSON_AddStringToObject(doc, "jobID", id);
    cJSON *names = cJSON_AddArrayToObject(doc, "columns");
    for (int k = 0; k < N_HISTORY_COLUMNS; k++) cJSON_AddItemToArray(names, cJSON_CreateString(HISTORY_COLUMNS[k]));
    cJSON *data = cJSON_AddObjectToObject(doc, "data");
    for (int k = 0; k < N_HISTORY_COLUMNS; k++) cols[k] = cJSON_AddArrayToObject(data, HISTORY_COLUMNS[k]);
  }
  int n = 0;
  while (sqlite3_step(st) == SQLITE_ROW) {
    for (int k = 0; k < N_HISTORY_COLUMNS; k++) {
      int integer = sqlite3_column_type(st, k) == SQLITE_INTEGER;
      double v = sqlite3_column_double(st, k);
      if (csv) {
        if (integer) tb_printf(&b, "%s%lld", k ? "," : "", (long long)sqlite3_column_int64(st, k));
        else tb_printf(&b, "%s%.9g", k ? "," : "", v);
      } else {
        cJSON_AddItemToArray(cols[k], sqlite3_column_type(st, k) == SQLITE_NULL ? cJSON_CreateNull() : cJSON_CreateNumber(v));
      }
    }
    if (csv) tb_printf(&b, "\n");
    n++;
  }
  sqlite3_finalize(st);
  store_release(rq->app->store, db);
  if (csv) {
    res = respond_text(rq, 200, "text/csv", b.p ? b.p : "", b.len);
    free(b.p);
    return res;
  }
  cJSON_AddNumberToObject(doc, "count", n);
  return respond_json(rq, 200, doc);
}

enum MHD_Result handle_job_events(const request *rq, const char *id)
{
  enum MHD_Result res;
  double since = -1;
  long limit = 100000, after = -1;
  if (query_double(rq, "since", 0, 1e30, &since, &res) || query_int(rq, "limit", 1, 1000000, &limit, &res) ||
      query_int(rq, "after", -1, 1L << 40, &after, &res))
    return res;
  sqlite3 *db = open_job(rq, id, 0, NULL, &res);
  if (!db) return res;
  sqlite3_stmt *st = store_prepare(db, "SELECT idx, time, step, element, x, y, z, area, mode, energy FROM events"
                                       " WHERE job = ?1 AND time > ?2 AND idx > ?3 ORDER BY idx LIMIT ?4");
  if (!st) {
    store_release(rq->app->store, db);
    return store_unavailable(rq);
  }
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  sqlite3_bind_double(st, 2, since);
  sqlite3_bind_int64(st, 3, after);
  sqlite3_bind_int64(st, 4, limit);
  int csv = wants_csv(rq);
  text_buf b = {0};
  cJSON *doc = cJSON_CreateObject(), *arr = cJSON_AddArrayToObject(doc, "events");
  if (csv) tb_printf(&b, "idx,time,step,element,x,y,z,area,mode,energy\n");
  int n = 0;
  while (sqlite3_step(st) == SQLITE_ROW) {
    double c[3] = {sqlite3_column_double(st, 4), sqlite3_column_double(st, 5), sqlite3_column_double(st, 6)};
    const char *mode = (const char *)sqlite3_column_text(st, 8);
    if (csv) {
      tb_printf(&b, "%lld,%.9g,%lld,%lld,%.9g,%.9g,%.9g,%.6g,%s,%.6g\n", (long long)sqlite3_column_int64(st, 0),
                sqlite3_column_double(st, 1), (long long)sqlite3_column_int64(st, 2), (long long)sqlite3_column_int64(st, 3),
                c[0], c[1], c[2], sqlite3_column_double(st, 7), mode ? mode : "", sqlite3_column_double(st, 9));
    } else {
      cJSON *e = cJSON_CreateObject();
      cJSON_AddNumberToObject(e, "idx", (double)sqlite3_column_int64(st, 0));
      cJSON_AddNumberToObject(e, "time", sqlite3_column_double(st, 1));
      cJSON_AddNumberToObject(e, "step", (double)sqlite3_column_int64(st, 2));
      cJSON_AddNumberToObject(e, "element", (double)sqlite3_column_int64(st, 3));
      cJSON_AddItemToObject(e, "centroid", cJSON_CreateDoubleArray(c, 3));
      cJSON_AddNumberToObject(e, "area", sqlite3_column_double(st, 7));
      cJSON_AddStringToObject(e, "mode", mode ? mode : "");
      cJSON_AddNumberToObject(e, "energy", sqlite3_column_double(st, 9));
      cJSON_AddItemToArray(arr, e);
    }
    n++;
  }
  sqlite3_finalize(st);
  store_release(rq->app->store, db);
  if (csv) {
    cJSON_Delete(doc);
    res = respond_text(rq, 200, "text/csv", b.p ? b.p : "", b.len);
    free(b.p);
    return res;
  }
  cJSON_AddNumberToObject(doc, "count", n);
  return respond_json(rq, 200, doc);
}

static const char *content_type_of(const char *name)
{
  const char *dot = strrchr(name, '.');
  if (!dot) return "application/octet-stream";
  if (!strcmp(dot, ".json")) return "application/json";
  if (!strcmp(dot, ".csv")) return "text/csv";
  if (!strcmp(dot, ".xmf")) return "application/xml";
  if (!strcmp(dot, ".h5")) return "application/x-hdf5";
  return "application/octet-stream";
}

enum MHD_Result handle_job_results(const request *rq, const char *id, const char *name)
{
  enum MHD_Result res;
  job_row job;
  sqlite3 *db = open_job(rq, id, 0, &job, &res);
  if (!db) return res;
  if (!job_state_is_final(job.state)) {
    char detail[160];
    snprintf(detail, sizeof detail, "the job is %s; results exist once it has finished", job.state);
    job_row_free(&job);
    store_release(rq->app->store, db);
    return respond_problem(rq, 404, "result-not-ready", "Result not ready", detail, NULL);
  }
  /* The name is only ever looked up, never joined to a path: no traversal. */
  sqlite3_stmt *st = store_prepare(db, "SELECT name, path, size, sha256 FROM artifacts WHERE job = ?1 AND (?2 IS NULL OR name = ?2) ORDER BY name");
  if (!st) {
    job_row_free(&job);
    store_release(rq->app->store, db);
    return store_unavailable(rq);
  }
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  if (name) sqlite3_bind_text(st, 2, name, -1, SQLITE_STATIC);
  cJSON *doc = cJSON_CreateObject();
  cJSON_AddStringToObject(doc, "jobID", id);
  cJSON_AddStringToObject(doc, "status", job.state);
  cJSON *sum = job.summary ? cJSON_Parse(job.summary) : NULL;
  cJSON_AddItemToObject(doc, "summary", sum ? sum : cJSON_CreateNull());
  cJSON *arts = cJSON_AddArrayToObject(doc, "artifacts");
  char path[1400] = "";
  int64_t size = -1;
  int n = 0;
  while (sqlite3_step(st) == SQLITE_ROW) {
    const char *an = (const char *)sqlite3_column_text(st, 0);
    snprintf(path, sizeof path, "%s", (const char *)sqlite3_column_text(st, 1));
    cJSON *a = cJSON_CreateObject();
    char href[256];
    snprintf(href, sizeof href, "/api/v1/jobs/%s/results/%s", id, an);
    cJSON_AddStringToObject(a, "name", an);
    cJSON_AddStringToObject(a, "type", content_type_of(an));
    size = sqlite3_column_int64(st, 2);
    cJSON_AddNumberToObject(a, "size", (double)size);
    cJSON_AddStringToObject(a, "sha256", (const char *)sqlite3_column_text(st, 3));
    cJSON_AddStringToObject(a, "href", href);
    cJSON_AddItemToArray(arts, a);
    n++;
  }
  sqlite3_finalize(st);
  job_row_free(&job);
  store_release(rq->app->store, db);
  if (!name) return respond_json(rq, 200, doc);
  cJSON_Delete(doc);
  if (n == 0) return respond_problem(rq, 404, "no-such-result", "No such result", "this job has no result file of that name", NULL);
  return respond_file(rq, path, content_type_of(name), name, size);
}
