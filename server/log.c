#include "log.h"

#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <time.h>

static log_level min_level = LOG_INFO;
static pthread_mutex_t log_lock = PTHREAD_MUTEX_INITIALIZER; /* one line at a time */

void log_set_level(log_level min) { min_level = min; }

void log_event(log_level lvl, const char *event, const char *fmt, ...)
{
  static const char *names[] = {"debug", "info", "warn", "error"};
  if (lvl < min_level) return;
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  struct tm tm;
  gmtime_r(&ts.tv_sec, &tm);
  char when[32];
  strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%S", &tm);
  pthread_mutex_lock(&log_lock);
  fprintf(stderr, "%s.%03ldZ %s %s", when, ts.tv_nsec / 1000000, names[lvl], event);
  if (fmt && *fmt) {
    fputc(' ', stderr);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
  }
  fputc('\n', stderr);
  fflush(stderr);
  pthread_mutex_unlock(&log_lock);
}
