/* Shared by jobs.c (queue, threads) and job_worker.c (one run). */
#ifndef FDEMD_JOBS_INTERNAL_H
#define FDEMD_JOBS_INTERNAL_H

#include <pthread.h>
#include <stdatomic.h>

#include "jobs.h"

typedef struct worker {
  jobs *owner;
  pthread_t thread;
  int index;
  char job[JOB_ID_LEN + 1]; /* "" when idle */
  atomic_int cancel;        /* set by DELETE /jobs/{id} */
} worker;

struct jobs {
  store *store;
  const fdemd_config *cfg;
  pthread_mutex_t lock;
  pthread_cond_t work_cv;   /* queue not empty, or stopping */
  pthread_cond_t stream_cv; /* stream events committed */
  char (*queue)[JOB_ID_LEN + 1];
  int q_head, q_len, q_cap;
  int q_reserved; /* slots taken by submits still writing the store */
  int store_trouble; /* workers retrying a refused commit (jobs_store_trouble) */
  worker *workers;
  int n_workers, started;
  atomic_int stopping;
  uint64_t stream_gen;
};

/* Runs one job to its end (or to a stop); job_worker.c. */
void job_worker_run(worker *w, const char *id);
/* After committing stream events. */
void jobs_notify_stream(jobs *j);

#endif
