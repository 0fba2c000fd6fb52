/* Job rows: the persistent side of a job's life (accepted -> running ->
 * successful | failed | dismissed). Transitions are conditional updates, so
 * that a cancel and a worker never both win. */
#ifndef FDEMD_JOB_STORE_H
#define FDEMD_JOB_STORE_H

#include <sqlite3.h>
#include <stdint.h>

#define JOB_ID_LEN 36 /* UUID text */

typedef struct job_row {
  char id[JOB_ID_LEN + 1];
  char name[128];
  char state[16];
  char created[32], started[32], finished[32], updated[32]; /* "" when not set */
  int progress;
  int starts;   /* times a worker took it up */
  char *message;
  char *live;    /* JSON: the "fdem" object of statusInfo */
  char *summary; /* JSON, once finished */
  char *scene;   /* only with job_store_get(..., with_scene = 1) */
  int ranks;     /* MPI ranks it runs on (POST ?ranks=N; 1: one process) */
} job_row;

void job_row_free(job_row *r);
int job_state_is_final(const char *state);

int job_store_insert(sqlite3 *db, const char *id, const char *name, const char *scene, int ranks);
/* 0 found, 1 no such job, -1 error. */
int job_store_get(sqlite3 *db, const char *id, int with_scene, job_row *out);
/* Calls `each` for jobs newest first (state NULL: any); stops when it returns nonzero. */
int job_store_list(sqlite3 *db, const char *state, int limit, int (*each)(const job_row *r, void *user), void *user);
/* Accepted and running jobs, oldest first: what a starting daemon must take up. */
int job_store_unfinished(sqlite3 *db, void (*each)(const job_row *r, void *user), void *user);

/* Moves a job to `to` if its state is one of `from` (comma-separated list,
 * e.g. "accepted,running"). Stamps started (to running) or finished (to a
 * final state). Returns 1 when it moved, 0 when not, -1 on error. */
int job_store_transition(sqlite3 *db, const char *id, const char *from, const char *to, const char *message,
                         const char *summary);
/* Live progress, inside the caller's transaction. */
int job_store_set_live(sqlite3 *db, const char *id, int progress, const char *live_json);
int job_store_set_message(sqlite3 *db, const char *id, const char *message);
int job_store_count(sqlite3 *db, const char *state);
/* The stream's last event number at the job's last checkpoint (-1: none
 * recorded): a resumed run cuts the stream back to it. */
int job_store_set_checkpoint_seq(sqlite3 *db, const char *id, int64_t seq);
/* At start-up: every job still `running` was running when the daemon died;
 * count it, and fail (with `message`) the jobs that reach max_crashes so
 * that a job that brings the daemon down is not started for ever. Returns
 * how many failed, or -1. */
int job_store_count_crashes(sqlite3 *db, int max_crashes, const char *message);
int64_t job_store_checkpoint_seq(sqlite3 *db, const char *id);

#endif
