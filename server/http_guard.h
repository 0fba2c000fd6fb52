/* What keeps one client from making fdemd unreachable, beside
 * libmicrohttpd's own connection limits:
 *  - a total deadline for each request's headers and body (the idle
 *    timeout alone lets a client trickle a byte every few seconds for
 *    ever): a watchdog shuts the socket of a request still being read
 *    after --request-deadline seconds; a request read whole is answered
 *    for as long as its answer takes (an event stream, a download);
 *  - event-stream clients capped in total and per job (each holds a
 *    thread and a connection for as long as it listens), so that they
 *    cannot take every slot from the rest of the API;
 *  - a few scenes parsed at a time (memory).
 */
#ifndef FDEMD_HTTP_GUARD_H
#define FDEMD_HTTP_GUARD_H

#include <microhttpd.h>

typedef struct http_guard http_guard;

http_guard *http_guard_create(double request_deadline_s, int max_streams, int max_streams_per_job);
void http_guard_destroy(http_guard *g); /* after MHD_stop_daemon */

/* MHD_OPTION_NOTIFY_CONNECTION callback (cls: the guard). */
void http_guard_on_connection(void *cls, struct MHD_Connection *conn, void **socket_context,
                              enum MHD_ConnectionNotificationCode toe);
/* The request on `conn` has been read whole (answering) or has been
 * answered (the next request's deadline starts). */
void http_guard_request_read(http_guard *g, struct MHD_Connection *conn);
void http_guard_request_done(http_guard *g, struct MHD_Connection *conn);

/* A stream client for job `id`: 0 when admitted (release it once), -1 when
 * the caps are reached. */
int http_guard_stream_acquire(http_guard *g, const char *id);
void http_guard_stream_release(http_guard *g, const char *id);

/* Parsing a scene takes many times its text's memory: a few at a time
 * keep 64 concurrent 1 MiB uploads from taking gigabytes. 0 when entered
 * (leave it once), -1 after wait_ms. */
int http_guard_parse_enter(http_guard *g, int wait_ms);
void http_guard_parse_leave(http_guard *g);

#endif
