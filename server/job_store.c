#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "job_store.h"
#include "store.h"

#define JOB_COLUMNS "id, name, state, created, IFNULL(started,''), IFNULL(finished,''), updated, progress, starts, message, live, summary, ranks"

void job_row_free(job_row *r)
{
  free(r->message);
  free(r->live);
  free(r->summary);
  free(r->scene);
  memset(r, 0, sizeof *r);
}

int job_state_is_final(const char *state)
{
  return !strcmp(state, "successful") || !strcmp(state, "failed") || !strcmp(state, "dismissed");
}

static void copy_text(char *dst, size_t n, sqlite3_stmt *st, int col)
{
  const unsigned char *t = sqlite3_column_text(st, col);
  snprintf(dst, n, "%s", t ? (const char *)t : "");
}

static char *dup_text(sqlite3_stmt *st, int col)
{
  const unsigned char *t = sqlite3_column_text(st, col);
  return t ? strdup((const char *)t) : NULL;
}

static void read_row(sqlite3_stmt *st, job_row *r)
{
  memset(r, 0, sizeof *r);
  copy_text(r->id, sizeof r->id, st, 0);
  copy_text(r->name, sizeof r->name, st, 1);
  copy_text(r->state, sizeof r->state, st, 2);
  copy_text(r->created, sizeof r->created, st, 3);
  copy_text(r->started, sizeof r->started, st, 4);
  copy_text(r->finished, sizeof r->finished, st, 5);
  copy_text(r->updated, sizeof r->updated, st, 6);
  r->progress = sqlite3_column_int(st, 7);
  r->starts = sqlite3_column_int(st, 8);
  r->message = dup_text(st, 9);
  r->live = dup_text(st, 10);
  r->summary = dup_text(st, 11);
  r->ranks = sqlite3_column_int(st, 12);
}

int job_store_insert(sqlite3 *db, const char *id, const char *name, const char *scene, int ranks)
{
  char now[32];
  store_now(now);
  sqlite3_exec(db, "PRAGMA synchronous=FULL", NULL, NULL, NULL);
  sqlite3_stmt *st = store_prepare(db, "INSERT INTO jobs(id, name, scene, state, message, created, updated, ranks) "
                                       "VALUES (?1, ?2, ?3, 'accepted', 'queued', ?4, ?4, ?5)");
  if (st) {
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, name, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 3, scene, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 4, now, -1, SQLITE_STATIC);
    sqlite3_bind_int(st, 5, ranks);
  }
  int rc = store_run(st);
  sqlite3_exec(db, "PRAGMA synchronous=NORMAL", NULL, NULL, NULL);
  return rc;
}

int job_store_get(sqlite3 *db, const char *id, int with_scene, job_row *out)
{
  sqlite3_stmt *st = store_prepare(db, "SELECT " JOB_COLUMNS ", scene FROM jobs WHERE id = ?1");
  if (!st) return -1;
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  int rc = sqlite3_step(st);
  int result = rc == SQLITE_ROW ? 0 : rc == SQLITE_DONE ? 1 : -1;
  if (result == 0) {
    read_row(st, out);
    if (with_scene) out->scene = dup_text(st, 13);
  }
  sqlite3_finalize(st);
  return result;
}

int job_store_list(sqlite3 *db, const char *state, int limit, int (*each)(const job_row *r, void *user), void *user)
{
  sqlite3_stmt *st = store_prepare(db, "SELECT " JOB_COLUMNS " FROM jobs WHERE ?1 IS NULL OR state = ?1 "
                                       "ORDER BY rowid DESC LIMIT ?2");
  if (!st) return -1;
  if (state) sqlite3_bind_text(st, 1, state, -1, SQLITE_STATIC);
  sqlite3_bind_int(st, 2, limit);
  int rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    job_row r;
    read_row(st, &r);
    int stop = each(&r, user);
    job_row_free(&r);
    if (stop) break;
  }
  sqlite3_finalize(st);
  return rc == SQLITE_DONE || rc == SQLITE_ROW ? 0 : -1;
}

int job_store_unfinished(sqlite3 *db, void (*each)(const job_row *r, void *user), void *user)
{
  sqlite3_stmt *st = store_prepare(db, "SELECT " JOB_COLUMNS " FROM jobs WHERE state IN ('accepted','running') ORDER BY rowid");
  if (!st) return -1;
  int rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    job_row r;
    read_row(st, &r);
    each(&r, user);
    job_row_free(&r);
  }
  sqlite3_finalize(st);
  return rc == SQLITE_DONE ? 0 : -1;
}

int job_store_transition(sqlite3 *db, const char *id, const char *from, const char *to, const char *message,
                         const char *summary)
{
  char now[32];
  store_now(now);
  /* State changes are the rows a user relies on: full sync (set outside a
   * transaction; a caller inside one has set it before BEGIN). */
  int own = sqlite3_get_autocommit(db);
  if (own) sqlite3_exec(db, "PRAGMA synchronous=FULL", NULL, NULL, NULL);
  sqlite3_stmt *st = store_prepare(
      db, "UPDATE jobs SET state = ?2, message = IFNULL(?3, message), updated = ?4,"
          " started = CASE WHEN ?2 = 'running' THEN ?4 ELSE started END,"
          " starts = starts + (?2 = 'running'),"
          " finished = CASE WHEN ?2 IN ('successful','failed','dismissed') THEN ?4 ELSE finished END,"
          " progress = CASE WHEN ?2 = 'successful' THEN 100 ELSE progress END,"
          " summary = IFNULL(?5, summary)"
          " WHERE id = ?1 AND instr(',' || ?6 || ',', ',' || state || ',') > 0");
  int changed = -1;
  if (st) {
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, to, -1, SQLITE_STATIC);
    if (message) sqlite3_bind_text(st, 3, message, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 4, now, -1, SQLITE_STATIC);
    if (summary) sqlite3_bind_text(st, 5, summary, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 6, from, -1, SQLITE_STATIC);
    if (store_run(st) == 0) changed = sqlite3_changes(db) > 0;
  }
  if (own) sqlite3_exec(db, "PRAGMA synchronous=NORMAL", NULL, NULL, NULL);
  return changed;
}

int job_store_set_live(sqlite3 *db, const char *id, int progress, const char *live_json)
{
  char now[32];
  store_now(now);
  sqlite3_stmt *st = store_prepare(db, "UPDATE jobs SET progress = ?2, live = ?3, updated = ?4 WHERE id = ?1");
  if (st) {
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    sqlite3_bind_int(st, 2, progress);
    sqlite3_bind_text(st, 3, live_json, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 4, now, -1, SQLITE_STATIC);
  }
  return store_run(st);
}

int job_store_set_message(sqlite3 *db, const char *id, const char *message)
{
  sqlite3_stmt *st = store_prepare(db, "UPDATE jobs SET message = ?2 WHERE id = ?1");
  if (st) {
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, message, -1, SQLITE_STATIC);
  }
  return store_run(st);
}

int job_store_count(sqlite3 *db, const char *state)
{
  sqlite3_stmt *st = store_prepare(db, "SELECT count(*) FROM jobs WHERE state = ?1");
  if (!st) return -1;
  sqlite3_bind_text(st, 1, state, -1, SQLITE_STATIC);
  int n = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int(st, 0) : -1;
  sqlite3_finalize(st);
  return n;
}

int job_store_set_checkpoint_seq(sqlite3 *db, const char *id, int64_t seq)
{
  sqlite3_stmt *st = store_prepare(db, "UPDATE jobs SET checkpoint_seq = ?2 WHERE id = ?1");
  if (st) {
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, seq);
  }
  return store_run(st);
}

int64_t job_store_checkpoint_seq(sqlite3 *db, const char *id)
{
  sqlite3_stmt *st = store_prepare(db, "SELECT IFNULL(checkpoint_seq, -1) FROM jobs WHERE id = ?1");
  if (!st) return -1;
  sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
  int64_t seq = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : -1;
  sqlite3_finalize(st);
  return seq;
}

int job_store_count_crashes(sqlite3 *db, int max_crashes, const char *message)
{
  char now[32];
  store_now(now);
  int bad = store_begin(db);
  sqlite3_stmt *st = bad ? NULL : store_prepare(db, "UPDATE jobs SET crashes = crashes + 1 WHERE state = 'running'");
  bad = bad || store_run(st) != 0;
  st = bad ? NULL
           : store_prepare(db, "UPDATE jobs SET state = 'failed', message = ?2, finished = ?3, updated = ?3"
                               " WHERE state IN ('accepted', 'running') AND crashes >= ?1");
  if (st) {
    sqlite3_bind_int(st, 1, max_crashes);
    sqlite3_bind_text(st, 2, message, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 3, now, -1, SQLITE_STATIC);
  }
  bad = bad || store_run(st) != 0;
  int failed = bad ? -1 : sqlite3_changes(db);
  if (bad || store_commit(db)) {
    store_rollback(db);
    return -1;
  }
  return failed;
}
