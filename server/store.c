#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>
#include <time.h>

#include "log.h"
#include "store.h"

#define POOL_MAX 32 /* idle connections kept; more may be open at once */

struct store {
  char path[1100];
  pthread_mutex_t lock;
  sqlite3 *idle[POOL_MAX];
  int n_idle;
};

static const char *SCHEMA =
    "CREATE TABLE IF NOT EXISTS jobs("
    "  id TEXT PRIMARY KEY, name TEXT NOT NULL, scene TEXT NOT NULL,"
    "  state TEXT NOT NULL CHECK (state IN ('accepted','running','successful','failed','dismissed')),"
    "  message TEXT NOT NULL DEFAULT '', created TEXT NOT NULL, started TEXT, finished TEXT, updated TEXT NOT NULL,"
    "  progress INTEGER NOT NULL DEFAULT 0, live TEXT, summary TEXT, starts INTEGER NOT NULL DEFAULT 0,"
    "  checkpoint_seq INTEGER, crashes INTEGER NOT NULL DEFAULT 0, ranks INTEGER NOT NULL DEFAULT 1);"
    "CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs(state);"
    "CREATE TABLE IF NOT EXISTS history("
    "  job TEXT NOT NULL, idx INTEGER NOT NULL, step INTEGER, time REAL, dt REAL, pressure REAL, volume REAL,"
    "  mass REAL, kinetic REAL, strain REAL, external_work REAL, damping REAL, fracture REAL, balance_error REAL,"
    "  broken_I INTEGER, broken_II INTEGER, broken_mixed INTEGER, wet_cracks INTEGER,"
    "  contact REAL, contacts INTEGER, crack_elements INTEGER,"
    "  PRIMARY KEY (job, idx)) WITHOUT ROWID;"
    "CREATE TABLE IF NOT EXISTS events("
    "  job TEXT NOT NULL, idx INTEGER NOT NULL, time REAL, step INTEGER, element INTEGER, x REAL, y REAL, z REAL,"
    "  area REAL, mode TEXT, energy REAL, face BLOB, PRIMARY KEY (job, idx)) WITHOUT ROWID;"
    "CREATE TABLE IF NOT EXISTS geometry(job TEXT PRIMARY KEY, bounds TEXT NOT NULL, cavity BLOB);"
    "CREATE TABLE IF NOT EXISTS stream("
    "  job TEXT NOT NULL, seq INTEGER NOT NULL, event TEXT NOT NULL, data TEXT NOT NULL,"
    "  PRIMARY KEY (job, seq)) WITHOUT ROWID;"
    "CREATE TABLE IF NOT EXISTS artifacts("
    "  job TEXT NOT NULL, name TEXT NOT NULL, path TEXT NOT NULL, size INTEGER NOT NULL, sha256 TEXT NOT NULL,"
    "  PRIMARY KEY (job, name)) WITHOUT ROWID;";

/* Schema versions (PRAGMA user_version): 1 the first, 2 adds the contact
 * columns of history, 3 the broken face of each event (events.face: 9
 * float64 little-endian, NULL for rows of older versions) and the geometry
 * table (a job's bounds and cavity, for viewers), jobs.checkpoint_seq
 * (the stream's position at the last checkpoint) and jobs.crashes (daemon
 * starts that found the job running: the daemon died during its run), 4
 * history.crack_elements (the crack elements that exist: adaptive insertion
 * adds them as the rock approaches failure), 5 jobs.ranks (the MPI ranks a
 * job asked for, 1 for the jobs before it). A database of an older fdemd is
 * upgraded in place; SCHEMA has already created missing tables. */
#define SCHEMA_VERSION 5

static int has_column(sqlite3 *db, const char *table, const char *column)
{
  sqlite3_stmt *st = NULL;
  int has = 0;
  if (sqlite3_prepare_v2(db, "SELECT count(*) FROM pragma_table_info(?1) WHERE name = ?2", -1, &st, NULL) == SQLITE_OK) {
    sqlite3_bind_text(st, 1, table, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, column, -1, SQLITE_STATIC);
    if (sqlite3_step(st) == SQLITE_ROW) has = sqlite3_column_int(st, 0) > 0;
  }
  sqlite3_finalize(st);
  return has;
}

static int migrate(sqlite3 *db, char **msg)
{
  sqlite3_stmt *st = NULL;
  int version = 0;
  if (sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &st, NULL) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
    version = sqlite3_column_int(st, 0);
  sqlite3_finalize(st);
  if (version >= SCHEMA_VERSION) return 0;
  /* A new database got the current tables from SCHEMA; an old one lacks columns. */
  char sql[1024];
  snprintf(sql, sizeof sql, "BEGIN IMMEDIATE;%s%s%s%s%s%s PRAGMA user_version = %d; COMMIT;",
           has_column(db, "history", "contact") ? ""
                                                : " ALTER TABLE history ADD COLUMN contact REAL;"
                                                  " ALTER TABLE history ADD COLUMN contacts INTEGER;",
           has_column(db, "events", "face") ? "" : " ALTER TABLE events ADD COLUMN face BLOB;",
           has_column(db, "jobs", "checkpoint_seq") ? "" : " ALTER TABLE jobs ADD COLUMN checkpoint_seq INTEGER;",
           has_column(db, "jobs", "crashes") ? "" : " ALTER TABLE jobs ADD COLUMN crashes INTEGER NOT NULL DEFAULT 0;",
           has_column(db, "history", "crack_elements") ? "" : " ALTER TABLE history ADD COLUMN crack_elements INTEGER;",
           has_column(db, "jobs", "ranks") ? "" : " ALTER TABLE jobs ADD COLUMN ranks INTEGER NOT NULL DEFAULT 1;",
           SCHEMA_VERSION);
  if (sqlite3_exec(db, sql, NULL, NULL, msg) == SQLITE_OK) return 0;
  sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
  return -1;
}

static sqlite3 *open_connection(const char *path)
{
  sqlite3 *db = NULL;
  if (sqlite3_open_v2(path, &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, NULL) != SQLITE_OK) {
    log_event(LOG_ERROR, "store_open_failed", "path=%s error=\"%s\"", path, db ? sqlite3_errmsg(db) : "out of memory");
    sqlite3_close(db);
    return NULL;
  }
  /* busy_timeout first: the pragmas below may need the lock themselves. */
  sqlite3_busy_timeout(db, 10000);
  char *msg = NULL;
  if (sqlite3_exec(db, "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=ON;", NULL, NULL, &msg) !=
      SQLITE_OK) {
    log_event(LOG_ERROR, "store_pragma_failed", "error=\"%s\"", msg ? msg : "?");
    sqlite3_free(msg);
    sqlite3_close(db);
    return NULL;
  }
  return db;
}

int store_open(const char *path, store **out, char *why, size_t why_len)
{
  *out = NULL;
  store *s = calloc(1, sizeof *s);
  if (!s) return -1;
  snprintf(s->path, sizeof s->path, "%s", path);
  pthread_mutex_init(&s->lock, NULL);
  sqlite3 *db = open_connection(path);
  char *msg = NULL;
  if (!db) {
    snprintf(why, why_len, "%s: cannot open the database", path);
  } else if (sqlite3_exec(db, SCHEMA, NULL, NULL, &msg) != SQLITE_OK || migrate(db, &msg) != 0) {
    snprintf(why, why_len, "%s: cannot create or upgrade the schema: %s", path, msg ? msg : "?");
    sqlite3_free(msg);
    sqlite3_close(db);
    db = NULL;
  }
  if (!db) {
    pthread_mutex_destroy(&s->lock);
    free(s);
    return -1;
  }
  s->idle[s->n_idle++] = db;
  *out = s;
  return 0;
}

void store_close(store *s)
{
  if (!s) return;
  for (int i = 0; i < s->n_idle; i++) sqlite3_close(s->idle[i]);
  pthread_mutex_destroy(&s->lock);
  free(s);
}

sqlite3 *store_acquire(store *s)
{
  pthread_mutex_lock(&s->lock);
  sqlite3 *db = s->n_idle ? s->idle[--s->n_idle] : NULL;
  pthread_mutex_unlock(&s->lock);
  return db ? db : open_connection(s->path);
}

void store_release(store *s, sqlite3 *db)
{
  if (!db) return;
  pthread_mutex_lock(&s->lock);
  if (s->n_idle < POOL_MAX) {
    s->idle[s->n_idle++] = db;
    db = NULL;
  }
  pthread_mutex_unlock(&s->lock);
  if (db) sqlite3_close(db);
}

static int exec_logged(sqlite3 *db, const char *sql)
{
  char *msg = NULL;
  if (sqlite3_exec(db, sql, NULL, NULL, &msg) == SQLITE_OK) return 0;
  log_event(LOG_ERROR, "store_error", "sql=\"%s\" error=\"%s\"", sql, msg ? msg : sqlite3_errmsg(db));
  sqlite3_free(msg);
  return -1;
}

int store_begin(sqlite3 *db) { return exec_logged(db, "BEGIN IMMEDIATE"); }
int store_commit(sqlite3 *db)
{
  if (exec_logged(db, "COMMIT") == 0) return 0;
  store_rollback(db);
  return -1;
}
void store_rollback(sqlite3 *db)
{
  if (!sqlite3_get_autocommit(db)) exec_logged(db, "ROLLBACK");
}

sqlite3_stmt *store_prepare(sqlite3 *db, const char *sql)
{
  sqlite3_stmt *st = NULL;
  if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK) {
    log_event(LOG_ERROR, "store_prepare_failed", "sql=\"%.80s\" error=\"%s\"", sql, sqlite3_errmsg(db));
    return NULL;
  }
  return st;
}

int store_run(sqlite3_stmt *st)
{
  if (!st) return -1;
  int rc = sqlite3_step(st);
  if (rc != SQLITE_DONE && rc != SQLITE_ROW)
    log_event(LOG_ERROR, "store_step_failed", "error=\"%s\"", sqlite3_errmsg(sqlite3_db_handle(st)));
  sqlite3_finalize(st);
  return rc == SQLITE_DONE || rc == SQLITE_ROW ? 0 : -1;
}

void store_now(char out[32])
{
  struct timeval tv;
  gettimeofday(&tv, NULL);
  struct tm tm;
  gmtime_r(&tv.tv_sec, &tm);
  size_t n = strftime(out, 32, "%Y-%m-%dT%H:%M:%S", &tm);
  snprintf(out + n, 32 - n, ".%03dZ", (int)(tv.tv_usec / 1000));
}
