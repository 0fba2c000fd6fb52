/* The URL map of the API (api/openapi.yaml) and the token check. */
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "http.h"

#define API "/api/v1"

/* Equal-time comparison: the time taken does not tell how much matched. */
static int same_secret(const char *a, const char *b)
{
  size_t la = strlen(a), lb = strlen(b);
  unsigned char diff = (unsigned char)(la != lb);
  for (size_t i = 0; i < la; i++) diff |= (unsigned char)(a[i] ^ b[i % (lb ? lb : 1)]);
  return diff == 0;
}

static int valid_job_id(const char *s, size_t n);

/* The event stream's own route, API/jobs/{id}/stream, and no other path. */
static int stream_route(const char *path)
{
  const char *prefix = API "/jobs/";
  size_t n = strlen(prefix);
  return !strncmp(path, prefix, n) && valid_job_id(path + n, JOB_ID_LEN) && !strcmp(path + n + JOB_ID_LEN, "/stream");
}

static int authorized(const request *rq)
{
  const char *token = rq->app->cfg->token;
  if (!token[0]) return 1;
  const char *auth = header(rq, "Authorization");
  /* The scheme's name is case-insensitive (RFC 9110 11.1). */
  if (auth && !strncasecmp(auth, "Bearer ", 7) && same_secret(auth + 7, token)) return 1;
  /* EventSource cannot send headers: the stream (only) takes the token as a parameter. */
  const char *qt = query_text(rq, "access_token");
  return qt && stream_route(rq->path) && same_secret(qt, token);
}

/* A port as in a Host header: 1 to 5 digits, nothing else (no sign, no space). */
static int parse_port(const char *s, long *port)
{
  size_t n = strspn(s, "0123456789");
  if (n == 0 || n > 5 || s[n]) return 0;
  *port = strtol(s, NULL, 10);
  return *port <= 65535;
}

/* The Host header, split: name (brackets of an IPv6 literal removed) and
 * port (80 when absent). 0 when it cannot be read: a name with a colon
 * outside brackets is two ports or an unbracketed IPv6 literal. */
static int split_host(const char *h, char *name, size_t cap, long *port)
{
  const char *end, *colon;
  if (h[0] == '[') {
    end = strchr(h, ']');
    if (!end) return 0;
    h++;
    colon = end[1] == ':' ? end + 1 : NULL;
    if (end[1] && !colon) return 0;
  } else {
    colon = strchr(h, ':');
    end = colon ? colon : h + strlen(h);
  }
  if ((size_t)(end - h) >= cap || end == h) return 0;
  memcpy(name, h, (size_t)(end - h));
  name[end - h] = 0;
  *port = 80;
  return !colon || parse_port(colon + 1, port);
}

/* A page from another site, open in the user's browser, can send requests
 * to a daemon on the loopback address: directly (its Origin then names
 * that site) or through a DNS name it rebinds to 127.0.0.1 (its Host then
 * names it). So a loopback daemon answers only Host names of this machine
 * (any port: an SSH tunnel from another port is the same machine's user),
 * and any daemon only an Origin equal to its Host (the dashboard's own
 * pages). Clients without a browser (curl, scripts) send no Origin. 0 when
 * allowed; else the reason, for a 403. */
static const char *foreign_request(const request *rq)
{
  const char *host = header(rq, "Host"), *origin = header(rq, "Origin");
  if (host && config_host_is_loopback(rq->app->cfg->host)) {
    char name[256];
    long port;
    if (!split_host(host, name, sizeof name, &port) || !(config_host_is_loopback(name) || !strcmp(name, rq->app->cfg->host)))
      return "the Host header does not name this daemon (fdemd answers only its own address on a loopback listen)";
  }
  if (origin) {
    const char *rest = !strncmp(origin, "http://", 7) ? origin + 7 : NULL;
    if (!host || !rest || strcasecmp(rest, host) != 0)
      return "cross-origin request: fdemd answers only pages it served itself (the Origin must match the Host)";
  }
  return NULL;
}

/* A job id is a UUID; anything else cannot name a job (and never reaches SQL or a path). */
static int valid_job_id(const char *s, size_t n)
{
  if (n != 36) return 0;
  for (size_t i = 0; i < n; i++) {
    char ch = s[i];
    int dash = i == 8 || i == 13 || i == 18 || i == 23;
    if (dash ? ch != '-' : !((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f'))) return 0;
  }
  return 1;
}

static enum MHD_Result not_found(const request *rq)
{
  return respond_problem(rq, 404, "not-found", "Not found", "no such resource; the API is described at " API "/openapi.yaml", NULL);
}

static enum MHD_Result no_such_job(const request *rq)
{
  return respond_problem(rq, 404, "no-such-job", "No such job", "there is no job with this id", NULL);
}

static enum MHD_Result method_not_allowed(const request *rq, const char *allow)
{
  char detail[128];
  snprintf(detail, sizeof detail, "%s is not allowed here; use %s", rq->method, allow);
  return respond_problem(rq, 405, "method-not-allowed", "Method not allowed", detail, NULL);
}

/* /api/v1/jobs/{id}[/{what}[/{name}]] */
static enum MHD_Result route_job(const request *rq, const char *rest)
{
  const char *slash = strchr(rest, '/');
  size_t idlen = slash ? (size_t)(slash - rest) : strlen(rest);
  if (!valid_job_id(rest, idlen)) return no_such_job(rq);
  char id[JOB_ID_LEN + 1];
  memcpy(id, rest, JOB_ID_LEN);
  id[JOB_ID_LEN] = 0;
  int get = !strcmp(rq->method, "GET") || !strcmp(rq->method, "HEAD");
  if (!slash || !slash[1]) {
    if (get || !strcmp(rq->method, "DELETE")) return handle_job(rq, id);
    return method_not_allowed(rq, "GET or DELETE");
  }
  const char *what = slash + 1;
  if (!get) return method_not_allowed(rq, "GET");
  if (!strcmp(what, "history")) return handle_job_history(rq, id);
  if (!strcmp(what, "events")) return handle_job_events(rq, id);
  if (!strcmp(what, "stream")) return handle_job_stream(rq, id);
  if (!strcmp(what, "scene")) return handle_job_scene(rq, id);
  if (!strcmp(what, "geometry")) return handle_job_geometry(rq, id);
  if (!strcmp(what, "fractures")) return handle_job_fractures(rq, id);
  if (!strcmp(what, "results")) return handle_job_results(rq, id, NULL);
  if (!strncmp(what, "results/", 8) && what[8]) return handle_job_results(rq, id, what + 8);
  return not_found(rq);
}

enum MHD_Result route_request(const request *rq)
{
  const char *p = rq->path;
  const char *foreign = foreign_request(rq);
  if (foreign) return respond_problem(rq, 403, "forbidden-origin", "Forbidden", foreign, NULL);
  int get = !strcmp(rq->method, "GET") || !strcmp(rq->method, "HEAD");
  if (strncmp(p, API, strlen(API)) != 0 || (p[strlen(API)] != '/' && p[strlen(API)] != 0)) {
    if (!get) return method_not_allowed(rq, "GET");
    return handle_static(rq);
  }
  p += strlen(API);
  if (!strcmp(p, "/health")) return get ? handle_health(rq) : method_not_allowed(rq, "GET");
  if (!authorized(rq))
    return respond_problem(rq, 401, "unauthorized", "Unauthorized",
                           "this server needs 'Authorization: Bearer TOKEN' (the token fdemd was started with)", NULL);
  if (!strcmp(p, "/jobs") || !strcmp(p, "/jobs/")) return handle_jobs_collection(rq);
  if (!strncmp(p, "/jobs/", 6)) return route_job(rq, p + 6);
  if (!strcmp(p, "/examples") || !strcmp(p, "/examples/")) return get ? handle_examples(rq, NULL) : method_not_allowed(rq, "GET");
  if (!strncmp(p, "/examples/", 10)) return get ? handle_examples(rq, p + 10) : method_not_allowed(rq, "GET");
  if (!strcmp(p, "/openapi.yaml") || !strcmp(p, "/scene.schema.json")) return get ? handle_static(rq) : method_not_allowed(rq, "GET");
  return not_found(rq);
}
