/* The job store: one SQLite database (WAL) in the data folder.
 *
 * Tables (schema in store.c): jobs (scene, state, timestamps, message,
 * live progress, summary), history (injection history samples), events
 * (fracture events), stream (the server-sent event log of each job, so a
 * client that reconnects gets what it missed) and artifacts (result files
 * with size and sha256, registered once complete).
 *
 * SQLite connections are not shared between threads: a thread takes one
 * from the pool for the length of its work and gives it back. Every write
 * is a BEGIN IMMEDIATE transaction; every statement is prepared with bound
 * parameters. Committed rows survive kill -9 (WAL, synchronous=NORMAL);
 * job state changes are written with synchronous=FULL so that they also
 * survive a power loss.
 */
#ifndef FDEMD_STORE_H
#define FDEMD_STORE_H

#include <sqlite3.h>
#include <stddef.h>

typedef struct store store;

int store_open(const char *path, store **out, char *why, size_t why_len);
void store_close(store *s);

sqlite3 *store_acquire(store *s);
void store_release(store *s, sqlite3 *db);

/* BEGIN IMMEDIATE / COMMIT / ROLLBACK; 0 on success (errors are logged). */
int store_begin(sqlite3 *db);
int store_commit(sqlite3 *db);
void store_rollback(sqlite3 *db);
/* Prepares a statement; NULL (logged) on failure. */
sqlite3_stmt *store_prepare(sqlite3 *db, const char *sql);
/* Steps a statement that returns no rows, then finalizes it; 0 on success. */
int store_run(sqlite3_stmt *st);
/* Current time as RFC 3339 UTC with milliseconds. */
void store_now(char out[32]);

#endif
