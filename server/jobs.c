#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "jobs_internal.h"
#include "log.h"
#include "series_store.h"

static void new_job_id(char id[JOB_ID_LEN + 1])
{
  unsigned char b[16];
  if (getrandom(b, sizeof b, 0) != (ssize_t)sizeof b) { /* never in practice; still unique enough */
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    for (int i = 0; i < 16; i++) b[i] = (unsigned char)((ts.tv_nsec >> (i % 4 * 8)) ^ (ts.tv_sec >> (i % 8)) ^ (i * 37));
  }
  b[6] = (unsigned char)((b[6] & 0x0F) | 0x40); /* version 4 */
  b[8] = (unsigned char)((b[8] & 0x3F) | 0x80); /* RFC 4122 variant */
  snprintf(id, JOB_ID_LEN + 1, "%02x%02x%02x%02x-%02x%02x-%02x%02x-%02x%02x-%02x%02x%02x%02x%02x%02x", b[0], b[1], b[2],
           b[3], b[4], b[5], b[6], b[7], b[8], b[9], b[10], b[11], b[12], b[13], b[14], b[15]);
}

jobs *jobs_create(store *st, const fdemd_config *cfg)
{
  jobs *j = calloc(1, sizeof *j);
  if (!j) return NULL;
  j->store = st;
  j->cfg = cfg;
  j->n_workers = cfg->workers;
  /* Room for the queue limit plus what a restart may bring back. */
  j->q_cap = cfg->queue_max;
  j->queue = calloc((size_t)j->q_cap, sizeof *j->queue);
  j->workers = calloc((size_t)j->n_workers, sizeof *j->workers);
  if (!j->queue || !j->workers) {
    free(j->queue);
    free(j->workers);
    free(j);
    return NULL;
  }
  pthread_mutex_init(&j->lock, NULL);
  pthread_cond_init(&j->work_cv, NULL);
  pthread_cond_init(&j->stream_cv, NULL);
  return j;
}

/* With the lock held. */
static int queue_push(jobs *j, const char *id)
{
  if (j->q_len == j->q_cap) {
    int cap = j->q_cap * 2;
    char(*q)[JOB_ID_LEN + 1] = calloc((size_t)cap, sizeof *q);
    if (!q) return -1;
    for (int i = 0; i < j->q_len; i++) memcpy(q[i], j->queue[(j->q_head + i) % j->q_cap], JOB_ID_LEN + 1);
    free(j->queue);
    j->queue = q;
    j->q_head = 0;
    j->q_cap = cap;
  }
  memcpy(j->queue[(j->q_head + j->q_len) % j->q_cap], id, JOB_ID_LEN + 1);
  j->q_len++;
  return 0;
}

/* With the lock held: removes id from the queue; 1 when it was there. */
static int queue_remove(jobs *j, const char *id)
{
  for (int i = 0; i < j->q_len; i++) {
    int at = (j->q_head + i) % j->q_cap;
    if (strcmp(j->queue[at], id)) continue;
    for (int k = i; k + 1 < j->q_len; k++)
      memcpy(j->queue[(j->q_head + k) % j->q_cap], j->queue[(j->q_head + k + 1) % j->q_cap], JOB_ID_LEN + 1);
    j->q_len--;
    return 1;
  }
  return 0;
}

static void *worker_main(void *arg)
{
  worker *w = arg;
  jobs *j = w->owner;
#ifdef _OPENMP
  omp_set_num_threads(j->cfg->threads_per_job); /* this thread's parallel regions only */
#endif
  for (;;) {
    pthread_mutex_lock(&j->lock);
    while (!j->stopping && j->q_len == 0) pthread_cond_wait(&j->work_cv, &j->lock);
    if (j->stopping) {
      pthread_mutex_unlock(&j->lock);
      break;
    }
    memcpy(w->job, j->queue[j->q_head], JOB_ID_LEN + 1);
    j->q_head = (j->q_head + 1) % j->q_cap;
    j->q_len--;
    atomic_store(&w->cancel, 0);
    pthread_mutex_unlock(&j->lock);

    char id[JOB_ID_LEN + 1];
    memcpy(id, w->job, sizeof id);
    job_worker_run(w, id);

    pthread_mutex_lock(&j->lock);
    w->job[0] = 0;
    pthread_mutex_unlock(&j->lock);
  }
  return NULL;
}

/* With the lock held. */
static int queued(const jobs *j, const char *id)
{
  for (int i = 0; i < j->q_len; i++)
    if (!strcmp(j->queue[(j->q_head + i) % j->q_cap], id)) return 1;
  return 0;
}

static void requeue_unfinished(const job_row *r, void *user)
{
  jobs *j = user;
  /* A job submitted since the daemon began listening is queued already. */
  if (queued(j, r->id) || queue_push(j, r->id) != 0) return;
  log_event(LOG_INFO, "job_requeued", "job=%s state=%s starts=%d", r->id, r->state, r->starts);
}

int jobs_start(jobs *j)
{
  sqlite3 *db = store_acquire(j->store);
  if (!db) return -1;
  /* A daemon killed between a job's end and its stream's "done" (or one
   * older than that being one transaction) left streams open for ever. */
  char message[200];
  snprintf(message, sizeof message, "the daemon died during %d runs of this job; it is not started again (fdemd --max-starts)",
           j->cfg->max_starts);
  int looping = job_store_count_crashes(db, j->cfg->max_starts, message);
  if (looping > 0) log_event(LOG_WARN, "jobs_failed_crash_loop", "jobs=%d max_starts=%d", looping, j->cfg->max_starts);
  int closed = looping < 0 ? -1 : series_close_finished_streams(db);
  if (closed > 0) log_event(LOG_INFO, "streams_closed", "jobs=%d", closed);
  pthread_mutex_lock(&j->lock);
  int rc = closed < 0 ? -1 : job_store_unfinished(db, requeue_unfinished, j);
  pthread_mutex_unlock(&j->lock);
  store_release(j->store, db);
  if (rc != 0) return -1;
  for (int i = 0; i < j->n_workers; i++) {
    worker *w = &j->workers[i];
    w->owner = j;
    w->index = i;
    if (pthread_create(&w->thread, NULL, worker_main, w) != 0) {
      log_event(LOG_ERROR, "worker_start_failed", "worker=%d error=\"%s\"", i, strerror(errno));
      jobs_stop(j);
      return -1;
    }
    j->started++;
  }
  return 0;
}

void jobs_stop(jobs *j)
{
  pthread_mutex_lock(&j->lock);
  atomic_store(&j->stopping, 1);
  pthread_cond_broadcast(&j->work_cv);
  pthread_cond_broadcast(&j->stream_cv);
  pthread_mutex_unlock(&j->lock);
  for (int i = 0; i < j->started; i++) pthread_join(j->workers[i].thread, NULL);
  j->started = 0;
}

void jobs_destroy(jobs *j)
{
  if (!j) return;
  pthread_mutex_destroy(&j->lock);
  pthread_cond_destroy(&j->work_cv);
  pthread_cond_destroy(&j->stream_cv);
  free(j->queue);
  free(j->workers);
  free(j);
}

submit_result jobs_submit(jobs *j, const char *name, const char *scene_text, int ranks, job_row *out)
{
  char id[JOB_ID_LEN + 1];
  memset(out, 0, sizeof *out);
  new_job_id(id);
  /* The slot is taken under the lock that pushes, so concurrent submits
   * cannot all pass the check; the store is written outside it. */
  pthread_mutex_lock(&j->lock);
  int full = j->q_len + j->q_reserved >= j->cfg->queue_max;
  if (!full) j->q_reserved++;
  pthread_mutex_unlock(&j->lock);
  if (full) return SUBMIT_QUEUE_FULL;
  sqlite3 *db = store_acquire(j->store);
  int rc = db ? job_store_insert(db, id, name, scene_text, ranks) : -1;
  if (rc == 0) {
    char data[128];
    snprintf(data, sizeof data, "{\"status\":\"accepted\",\"message\":\"queued\"}");
    if (series_add_stream(db, id, 1, "status", data) != 0) rc = -1;
  }
  if (rc == 0 && job_store_get(db, id, 0, out) != 0) rc = -1;
  store_release(j->store, db);
  pthread_mutex_lock(&j->lock);
  j->q_reserved--;
  if (rc != 0) {
    pthread_mutex_unlock(&j->lock);
    return SUBMIT_STORE_ERROR;
  }
  rc = queue_push(j, id);
  pthread_cond_signal(&j->work_cv);
  pthread_mutex_unlock(&j->lock);
  return rc == 0 ? SUBMIT_OK : SUBMIT_STORE_ERROR;
}

static int publish_dismissed(sqlite3 *db, const char *id)
{
  int64_t seq = series_last_stream_seq(db, id);
  if (seq < 0) return -1;
  return series_add_stream(db, id, seq + 1, "done", "{\"status\":\"dismissed\",\"message\":\"dismissed by request\"}");
}

cancel_result jobs_cancel(jobs *j, const char *id)
{
  sqlite3 *db = store_acquire(j->store);
  if (!db) return CANCEL_ERROR;
  cancel_result out = CANCEL_ERROR;
  pthread_mutex_lock(&j->lock);
  int queued = queue_remove(j, id), running = 0;
  for (int i = 0; i < j->n_workers && !queued; i++)
    if (!strcmp(j->workers[i].job, id)) {
      atomic_store(&j->workers[i].cancel, 1); /* the worker stops at its next progress check */
      running = 1;
    }
  pthread_mutex_unlock(&j->lock);
  /* The row says dismissed at once, so that a client polling right after sees it;
   * a running worker leaves it so and adds the summary when it stops. */
  /* A job no worker runs gets its state and its stream's "done" in one
   * transaction (killed between the two, it would be dismissed with its
   * stream open forever); a running one gets "done" from its worker. */
  int moved = store_begin(db) ? -1 : job_store_transition(db, id, "accepted,running", "dismissed", "dismissed by request", NULL);
  if (moved == 1 && !running && publish_dismissed(db, id) != 0) moved = -1;
  if (moved < 0 || store_commit(db)) {
    store_rollback(db);
    moved = -1;
  }
  if (moved == 1) {
    out = CANCEL_DONE;
  } else if (moved == 0) {
    job_row r;
    int found = job_store_get(db, id, 0, &r);
    out = found == 1 ? CANCEL_NOT_FOUND : found == 0 && !strcmp(r.state, "dismissed") ? CANCEL_ALREADY
        : found == 0 ? CANCEL_FINISHED : CANCEL_ERROR;
    if (found == 0) job_row_free(&r);
  }
  store_release(j->store, db);
  if (!running) jobs_notify_stream(j);
  return out;
}

void jobs_get_stats(jobs *j, jobs_stats *out)
{
  pthread_mutex_lock(&j->lock);
  out->workers = j->n_workers;
  out->busy = 0;
  for (int i = 0; i < j->n_workers; i++) out->busy += j->workers[i].job[0] != 0;
  out->queued = j->q_len;
  out->queue_max = j->cfg->queue_max;
  out->store_trouble = j->store_trouble;
  pthread_mutex_unlock(&j->lock);
}

void jobs_notify_stream(jobs *j)
{
  pthread_mutex_lock(&j->lock);
  j->stream_gen++;
  pthread_cond_broadcast(&j->stream_cv);
  pthread_mutex_unlock(&j->lock);
}

uint64_t jobs_stream_generation(jobs *j)
{
  pthread_mutex_lock(&j->lock);
  uint64_t g = j->stream_gen;
  pthread_mutex_unlock(&j->lock);
  return g;
}

int jobs_stopping(jobs *j) { return atomic_load(&j->stopping); }

static struct timespec deadline_in(int ms)
{
  struct timespec until;
  clock_gettime(CLOCK_REALTIME, &until);
  until.tv_sec += ms / 1000;
  until.tv_nsec += (long)(ms % 1000) * 1000000L;
  if (until.tv_nsec >= 1000000000L) {
    until.tv_sec++;
    until.tv_nsec -= 1000000000L;
  }
  return until;
}

void jobs_sleep(jobs *j, unsigned ms)
{
  struct timespec until = deadline_in((int)ms);
  pthread_mutex_lock(&j->lock);
  while (!j->stopping && pthread_cond_timedwait(&j->stream_cv, &j->lock, &until) != ETIMEDOUT) {
  }
  pthread_mutex_unlock(&j->lock);
}

void jobs_store_trouble(jobs *j, int delta)
{
  pthread_mutex_lock(&j->lock);
  j->store_trouble += delta;
  pthread_mutex_unlock(&j->lock);
}

int jobs_wait_stream(jobs *j, uint64_t *seen, int timeout_ms)
{
  struct timespec until = deadline_in(timeout_ms);
  int result = 0;
  pthread_mutex_lock(&j->lock);
  while (!j->stopping && j->stream_gen == *seen)
    if (pthread_cond_timedwait(&j->stream_cv, &j->lock, &until) == ETIMEDOUT) break;
  if (j->stopping) result = -1;
  else if (j->stream_gen != *seen) result = 1;
  *seen = j->stream_gen;
  pthread_mutex_unlock(&j->lock);
  return result;
}
