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
  char line[2048];
  int n = 0;
  if (fmt && *fmt) {
    va_list ap;
    va_start(ap, fmt);
    n = vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
  }
  if (n < 0) n = 0;
  if ((size_t)n >= sizeof line) n = (int)sizeof line - 1;
  pthread_mutex_lock(&log_lock);
  fprintf(stderr, "%s.%03ldZ %s %s", when, ts.tv_nsec / 1000000, names[lvl], event);
  if (n) fputc(' ', stderr);
  for (int i = 0; i < n; i++) {
    unsigned char c = (unsigned char)line[i];
    if (c < 0x20 || c == 0x7f) fprintf(stderr, "\\x%02x", c);
    else fputc(c, stderr);
  }
  fputc('\n', stderr);
  fflush(stderr);
  pthread_mutex_unlock(&log_lock);
}

const char *log_quote(const char *s, char *buf, size_t cap)
{
  size_t o = 0;
  for (; s && *s && o + 3 < cap; s++) {
    if (*s == '"' || *s == '\\') buf[o++] = '\\';
    buf[o++] = *s;
  }
  if (cap) buf[o] = 0;
  return buf;
}
