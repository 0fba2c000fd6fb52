/* Structured log lines on stderr: one event per line, key=value pairs after
 * a timestamp and a level, so that journald and grep both read them:
 *   2026-12-14T01:02:03.456Z info job_started job=3f2a... tets=4429
 */
#ifndef FDEMD_LOG_H
#define FDEMD_LOG_H

#include <stddef.h>

typedef enum { LOG_DEBUG, LOG_INFO, LOG_WARN, LOG_ERROR } log_level;

void log_set_level(log_level min);
/* `event` is a short snake_case name; fmt adds " key=value" pairs. */
/* `event` is a short snake_case name; fmt adds " key=value" pairs. Control
 * characters in the line are written as \xNN, so no text can start a line
 * of its own. */
void log_event(log_level lvl, const char *event, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* A value for key="...": `s` with '"' and '\\' escaped (and cut to fit
 * `cap`), so a client's text (a scene name, a URL) cannot forge fields. */
const char *log_quote(const char *s, char *buf, size_t cap);

#endif
