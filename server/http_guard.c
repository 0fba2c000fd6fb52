#include "http_guard.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "job_store.h" /* JOB_ID_LEN */
#include "log.h"

typedef struct tracked {
  struct tracked *prev, *next;
  int fd;
  int answering; /* the request is read whole: no deadline */
  int cut;       /* shut by the watchdog (logged once) */
  double since;  /* when the current request started */
} tracked;

typedef struct stream_slot {
  char id[JOB_ID_LEN + 1];
} stream_slot;

struct http_guard {
  pthread_mutex_t lock;
  pthread_cond_t wake;
  pthread_t watchdog;
  int stop, started;
  double deadline;
  tracked head; /* circular list of open connections */
  stream_slot *streams;
  int n_streams, max_streams, max_per_job;
  pthread_cond_t parse_free;
  int parsing; /* scenes being parsed now (each may take many times its text's size) */
};

#define MAX_PARSING 4

static double now_s(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void *watch(void *arg)
{
  http_guard *g = arg;
  pthread_mutex_lock(&g->lock);
  while (!g->stop) {
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    until.tv_nsec += 500000000L;
    if (until.tv_nsec >= 1000000000L) until.tv_sec++, until.tv_nsec -= 1000000000L;
    pthread_cond_timedwait(&g->wake, &g->lock, &until);
    double t = now_s();
    int cut = 0;
    for (tracked *c = g->head.next; c != &g->head; c = c->next)
      if (!c->answering && !c->cut && t - c->since > g->deadline) {
        /* The connection's own thread then sees the socket end and closes it. */
        shutdown(c->fd, SHUT_RDWR);
        c->cut = 1;
        cut++;
      }
    if (cut) log_event(LOG_WARN, "http_deadline", "connections=%d deadline_s=%g", cut, g->deadline);
  }
  pthread_mutex_unlock(&g->lock);
  return NULL;
}

http_guard *http_guard_create(double request_deadline_s, int max_streams, int max_streams_per_job)
{
  http_guard *g = calloc(1, sizeof *g);
  if (!g) return NULL;
  g->streams = calloc((size_t)(max_streams > 0 ? max_streams : 1), sizeof *g->streams);
  if (!g->streams) {
    free(g);
    return NULL;
  }
  pthread_mutex_init(&g->lock, NULL);
  pthread_cond_init(&g->wake, NULL);
  pthread_cond_init(&g->parse_free, NULL);
  g->deadline = request_deadline_s;
  g->max_streams = max_streams;
  g->max_per_job = max_streams_per_job;
  g->head.next = g->head.prev = &g->head;
  g->started = pthread_create(&g->watchdog, NULL, watch, g) == 0;
  if (!g->started) {
    http_guard_destroy(g);
    return NULL;
  }
  return g;
}

void http_guard_destroy(http_guard *g)
{
  if (!g) return;
  pthread_mutex_lock(&g->lock);
  g->stop = 1;
  pthread_cond_signal(&g->wake);
  pthread_mutex_unlock(&g->lock);
  if (g->started) pthread_join(g->watchdog, NULL);
  for (tracked *c = g->head.next, *n; c != &g->head; c = n) n = c->next, free(c);
  pthread_mutex_destroy(&g->lock);
  pthread_cond_destroy(&g->wake);
  pthread_cond_destroy(&g->parse_free);
  free(g->streams);
  free(g);
}

void http_guard_on_connection(void *cls, struct MHD_Connection *conn, void **socket_context,
                              enum MHD_ConnectionNotificationCode toe)
{
  http_guard *g = cls;
  if (toe == MHD_CONNECTION_NOTIFY_STARTED) {
    const union MHD_ConnectionInfo *ci = MHD_get_connection_info(conn, MHD_CONNECTION_INFO_CONNECTION_FD);
    tracked *c = calloc(1, sizeof *c);
    if (!c || !ci) {
      free(c);
      *socket_context = NULL;
      return;
    }
    c->fd = ci->connect_fd;
    c->since = now_s();
    pthread_mutex_lock(&g->lock);
    c->next = g->head.next, c->prev = &g->head;
    g->head.next->prev = c, g->head.next = c;
    pthread_mutex_unlock(&g->lock);
    *socket_context = c;
  } else if (*socket_context) {
    tracked *c = *socket_context;
    pthread_mutex_lock(&g->lock);
    c->prev->next = c->next, c->next->prev = c->prev;
    pthread_mutex_unlock(&g->lock);
    free(c);
    *socket_context = NULL;
  }
}

static void set_answering(http_guard *g, struct MHD_Connection *conn, int answering)
{
  const union MHD_ConnectionInfo *ci = MHD_get_connection_info(conn, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
  tracked *c = ci ? ci->socket_context : NULL;
  if (!c) return;
  pthread_mutex_lock(&g->lock);
  c->answering = answering;
  if (!answering) c->since = now_s(); /* a kept-alive connection: the next request's clock */
  pthread_mutex_unlock(&g->lock);
}

void http_guard_request_read(http_guard *g, struct MHD_Connection *conn) { set_answering(g, conn, 1); }
void http_guard_request_done(http_guard *g, struct MHD_Connection *conn) { set_answering(g, conn, 0); }

int http_guard_stream_acquire(http_guard *g, const char *id)
{
  pthread_mutex_lock(&g->lock);
  int same = 0;
  for (int i = 0; i < g->n_streams; i++) same += !strcmp(g->streams[i].id, id);
  int ok = g->n_streams < g->max_streams && same < g->max_per_job;
  if (ok) snprintf(g->streams[g->n_streams++].id, JOB_ID_LEN + 1, "%s", id);
  pthread_mutex_unlock(&g->lock);
  return ok ? 0 : -1;
}

void http_guard_stream_release(http_guard *g, const char *id)
{
  pthread_mutex_lock(&g->lock);
  for (int i = 0; i < g->n_streams; i++)
    if (!strcmp(g->streams[i].id, id)) {
      g->streams[i] = g->streams[--g->n_streams];
      break;
    }
  pthread_mutex_unlock(&g->lock);
}

int http_guard_parse_enter(http_guard *g, int wait_ms)
{
  struct timespec until;
  clock_gettime(CLOCK_REALTIME, &until);
  until.tv_sec += wait_ms / 1000;
  until.tv_nsec += (long)(wait_ms % 1000) * 1000000L;
  if (until.tv_nsec >= 1000000000L) until.tv_sec++, until.tv_nsec -= 1000000000L;
  pthread_mutex_lock(&g->lock);
  int timed_out = 0;
  while (g->parsing >= MAX_PARSING && !timed_out) timed_out = pthread_cond_timedwait(&g->parse_free, &g->lock, &until) != 0;
  int ok = g->parsing < MAX_PARSING;
  if (ok) g->parsing++;
  pthread_mutex_unlock(&g->lock);
  return ok ? 0 : -1;
}

void http_guard_parse_leave(http_guard *g)
{
  pthread_mutex_lock(&g->lock);
  g->parsing--;
  pthread_cond_signal(&g->parse_free);
  pthread_mutex_unlock(&g->lock);
}
