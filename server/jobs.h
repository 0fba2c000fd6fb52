/* The job manager: a bounded queue of accepted jobs and the worker threads
 * that run them (job_worker.c), plus the signal that tells stream readers
 * new events were committed.
 *
 * Memory holds only what is in flight (queue, which worker runs what, cancel
 * flags); everything a client reads comes from the store. On start the
 * manager takes up the jobs a previous daemon left accepted or running.
 */
#ifndef FDEMD_JOBS_H
#define FDEMD_JOBS_H

#include <stdint.h>

#include "config.h"
#include "job_store.h"
#include "store.h"

typedef struct jobs jobs;

typedef struct jobs_stats {
  int workers, busy, queued, queue_max;
  int store_trouble; /* workers retrying a commit the store refused */
} jobs_stats;

typedef enum { SUBMIT_OK, SUBMIT_QUEUE_FULL, SUBMIT_STORE_ERROR } submit_result;
typedef enum { CANCEL_DONE, CANCEL_ALREADY, CANCEL_NOT_FOUND, CANCEL_FINISHED, CANCEL_ERROR } cancel_result;

jobs *jobs_create(store *st, const fdemd_config *cfg);
/* Re-queues unfinished jobs from the store and starts the workers. */
int jobs_start(jobs *j);
/* Stops the workers: running jobs write a checkpoint and go back to
 * accepted, to resume at the next start. Wakes every stream reader. */
void jobs_stop(jobs *j);
void jobs_destroy(jobs *j);

/* Stores and queues a job; *out is its row as accepted (read before a
 * worker can take it up; caller frees). */
submit_result jobs_submit(jobs *j, const char *name, const char *scene_text, int ranks, job_row *out);
cancel_result jobs_cancel(jobs *j, const char *id);
void jobs_get_stats(jobs *j, jobs_stats *out);

/* Stream readers: the generation counts commits of stream events. Waits
 * until it differs from *seen (then updates it), `timeout_ms` passes, or
 * the daemon stops. Returns 1 changed, 0 timeout, -1 stopping. */
int jobs_wait_stream(jobs *j, uint64_t *seen, int timeout_ms);
uint64_t jobs_stream_generation(jobs *j);
int jobs_stopping(jobs *j);
/* Sleeps up to ms, less when the daemon stops. */
void jobs_sleep(jobs *j, unsigned ms);
/* Workers that cannot write the store now (+1 when one starts retrying,
 * -1 when it got through); /health is degraded while any does. */
void jobs_store_trouble(jobs *j, int delta);

#endif
