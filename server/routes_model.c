/* /jobs/{id}/scene, /geometry, /fractures: what a viewer needs to draw a
 * job's model and its cracks. The large arrays (cavity triangles, broken
 * faces) are written as JSON text here with 7 significant digits: cJSON
 * prints 17, which makes a fine cavity megabytes for no visible gain. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "http.h"
#include "job_store.h"
#include "series_store.h"
#include "text_buf.h"

/* One number of an array, comma first unless it is the array's first. */
static void jb_num(text_buf *b, int first, double v)
{
  if (isfinite(v)) tb_printf(b, "%s%.7g", first ? "" : ",", v);
  else tb_printf(b, "%snull", first ? "" : ",");
}

static enum MHD_Result answer(const request *rq, text_buf *b)
{
  enum MHD_Result res = b->bad ? respond_text(rq, 500, "text/plain", "out of memory\n", 14)
                               : respond_text(rq, 200, "application/json", b->p, b->len);
  free(b->p);
  return res;
}

enum MHD_Result handle_job_scene(const request *rq, const char *id)
{
  enum MHD_Result res;
  job_row row;
  sqlite3 *db = open_job(rq, id, 1, &row, &res);
  if (!db) return res;
  store_release(rq->app->store, db);
  const char *scene = row.scene ? row.scene : "{}";
  res = respond_text(rq, 200, "application/json", scene, strlen(scene));
  job_row_free(&row);
  return res;
}

/* Writes "cavity": {...} from the stored float64 blob (9 per triangle). */
static void cavity_json(text_buf *b, const unsigned char *blob, int bytes)
{
  int64_t n = blob && bytes > 0 ? bytes / 72 : 0;
  tb_printf(b, ",\"cavity\":{\"triangles\":%lld,\"positions\":[", (long long)n);
  for (int64_t i = 0; i < 9 * n; i++) jb_num(b, i == 0, series_unpack_f64(blob + 8 * i));
  tb_printf(b, "]}");
}

enum MHD_Result handle_job_geometry(const request *rq, const char *id)
{
  enum MHD_Result res;
  sqlite3 *db = open_job(rq, id, 0, NULL, &res);
  if (!db) return res;
  sqlite3_stmt *st = store_prepare(db, "SELECT bounds, cavity FROM geometry WHERE job = ?1");
  if (!st) {
    store_release(rq->app->store, db);
    return store_unavailable(rq);
  }
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  text_buf b = {0};
  if (sqlite3_step(st) == SQLITE_ROW) {
    /* The bounds are stored as a JSON array already (17 digits: they must enclose every vertex). */
    tb_printf(&b, "{\"built\":true,\"bounds\":%s", (const char *)sqlite3_column_text(st, 0));
    cavity_json(&b, sqlite3_column_blob(st, 1), sqlite3_column_bytes(st, 1));
    tb_printf(&b, "}");
  } else {
    tb_printf(&b, "{\"built\":false}"); /* queued, or still meshing */
  }
  sqlite3_finalize(st);
  store_release(rq->app->store, db);
  return answer(rq, &b);
}

/* The columns of /fractures, filled row by row. */
typedef struct fracture_columns {
  text_buf time, step, mode, element, faces;
  int64_t n;
} fracture_columns;

static void add_fracture(fracture_columns *c, sqlite3_stmt *st)
{
  int first = c->n == 0;
  jb_num(&c->time, first, sqlite3_column_double(st, 0));
  tb_printf(&c->step, "%s%lld", first ? "" : ",", (long long)sqlite3_column_int64(st, 1));
  tb_printf(&c->element, "%s%lld", first ? "" : ",", (long long)sqlite3_column_int64(st, 2));
  const char *mode = (const char *)sqlite3_column_text(st, 3);
  int known = mode && (!strcmp(mode, "I") || !strcmp(mode, "II") || !strcmp(mode, "mixed"));
  tb_printf(&c->mode, "%s\"%s\"", first ? "" : ",", known ? mode : "");
  const unsigned char *face = sqlite3_column_blob(st, 4);
  int has_face = face && sqlite3_column_bytes(st, 4) == 72;
  /* Rows of an fdemd older than the faces: the centroid three times (a
   * degenerate triangle a viewer can skip), so the columns stay aligned. */
  for (int k = 0; k < 9; k++)
    jb_num(&c->faces, first && k == 0, has_face ? series_unpack_f64(face + 8 * k) : sqlite3_column_double(st, 5 + k % 3));
  c->n++;
}

static int64_t count_events(sqlite3 *db, const char *id)
{
  sqlite3_stmt *st = store_prepare(db, "SELECT count(*) FROM events WHERE job = ?1");
  if (!st) return -1;
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  int64_t n = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : -1;
  sqlite3_finalize(st);
  return n;
}

static enum MHD_Result fractures_answer(const request *rq, long from, int64_t total, fracture_columns *c)
{
  text_buf b = {0};
  tb_printf(&b, "{\"first\":%ld,\"count\":%lld,\"total\":%lld", from, (long long)c->n, (long long)total);
  text_buf *cols[] = {&c->time, &c->step, &c->mode, &c->element, &c->faces};
  const char *names[] = {"time", "step", "mode", "element", "faces"};
  for (int i = 0; i < 5; i++) {
    b.bad |= cols[i]->bad;
    tb_printf(&b, ",\"%s\":[%.*s]", names[i], (int)cols[i]->len, cols[i]->p ? cols[i]->p : "");
    free(cols[i]->p);
  }
  tb_printf(&b, "}");
  return answer(rq, &b);
}

enum MHD_Result handle_job_fractures(const request *rq, const char *id)
{
  enum MHD_Result res;
  long from = 0, limit = 100000;
  if (query_int(rq, "from", 0, 1L << 40, &from, &res) || query_int(rq, "limit", 1, 1000000, &limit, &res)) return res;
  sqlite3 *db = open_job(rq, id, 0, NULL, &res);
  if (!db) return res;
  int64_t total = count_events(db, id);
  sqlite3_stmt *st = store_prepare(db, "SELECT time, step, element, mode, face, x, y, z FROM events"
                                       " WHERE job = ?1 AND idx >= ?2 ORDER BY idx LIMIT ?3");
  if (!st || total < 0) {
    sqlite3_finalize(st);
    store_release(rq->app->store, db);
    return store_unavailable(rq);
  }
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  sqlite3_bind_int64(st, 2, from);
  sqlite3_bind_int64(st, 3, limit);
  fracture_columns c = {0};
  while (sqlite3_step(st) == SQLITE_ROW) add_fracture(&c, st);
  sqlite3_finalize(st);
  store_release(rq->app->store, db);
  return fractures_answer(rq, from, total, &c);
}
