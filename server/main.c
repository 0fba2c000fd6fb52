/* fdemd: the fdem job service. Start-up, signals, shutdown. */
#include <errno.h>
#include <malloc.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/file.h>
#include <unistd.h>

#include "fdem/run.h"
#include "http.h"
#include "job_process.h"
#include "log.h"

/* One daemon per data folder: two would run the same queued jobs. */
static int lock_data_dir(const char *dir)
{
  char path[1200];
  snprintf(path, sizeof path, "%s/fdemd.lock", dir);
  int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return -1;
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    close(fd);
    errno = EWOULDBLOCK;
    return -1;
  }
  return fd; /* held until the process exits */
}

static void write_url_file(const char *dir, const char *host, int port)
{
  char path[1200], tmp[1200];
  snprintf(path, sizeof path, "%s/fdemd.url", dir);
  snprintf(tmp, sizeof tmp, "%s/.fdemd.url.tmp", dir);
  FILE *f = fopen(tmp, "w");
  if (!f) return;
  int v6 = strchr(host, ':') != NULL;
  fprintf(f, "http://%s%s%s:%d\n", v6 ? "[" : "", host, v6 ? "]" : "", port);
  if (fclose(f) == 0) rename(tmp, path);
}

int main(int argc, char **argv)
{
  /* A job's simulation: fdemd started again by its worker (job_process.h). */
  if (argc > 1 && !strcmp(argv[1], "--run-job")) return job_process_child_main(argc, argv);
  /* Few malloc arenas: with one per busy thread (glibc's default, up to 8
   * per core), memory freed after parsing a large scene stays held in each
   * connection thread's arena, and 64 uploads at once held 700 MB. */
  mallopt(M_ARENA_MAX, 2);
  fdemd_config cfg;
  int rc = config_parse(&cfg, argc, argv);
  if (rc) return rc > 0 ? 0 : 2;
  log_set_level(cfg.verbose ? LOG_DEBUG : LOG_INFO);

  /* Signals go to this thread only (sigwait below); block them before any thread starts. */
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &sigs, NULL);
  signal(SIGPIPE, SIG_IGN); /* a client that goes away is an error on its socket, not our death */

  /* Jobs, results and the store are the user's alone: folders 0700, files
   * 0600 (an existing data folder or database of an older fdemd too). */
  umask(077);
  char jobs_dir[1200], db_path[1200], why[1400];
  snprintf(jobs_dir, sizeof jobs_dir, "%s/jobs", cfg.data_dir);
  snprintf(db_path, sizeof db_path, "%s/fdemd.sqlite3", cfg.data_dir);
  if (fdem_make_dirs(jobs_dir) != 0) {
    log_event(LOG_ERROR, "startup_failed", "data_dir=%s error=\"cannot create: %s\"", cfg.data_dir, strerror(errno));
    return 4;
  }
  if (chmod(cfg.data_dir, 0700) != 0 || chmod(jobs_dir, 0700) != 0)
    log_event(LOG_WARN, "data_dir_mode", "data_dir=%s error=\"cannot make it 0700: %s\"", cfg.data_dir, strerror(errno));
  if (lock_data_dir(cfg.data_dir) < 0) {
    log_event(LOG_ERROR, "startup_failed", "data_dir=%s error=\"%s\"", cfg.data_dir,
              errno == EWOULDBLOCK ? "another fdemd is serving this data folder" : strerror(errno));
    return 4;
  }
  app a = {.cfg = &cfg};
  if (store_open(db_path, &a.store, why, sizeof why) != 0) {
    log_event(LOG_ERROR, "startup_failed", "error=\"%s\"", why);
    return 4;
  }
  if (chmod(db_path, 0600) != 0) log_event(LOG_WARN, "store_mode", "path=%s error=\"%s\"", db_path, strerror(errno));
  a.jobs = jobs_create(a.store, &cfg);
  if (!a.jobs) {
    log_event(LOG_ERROR, "startup_failed", "error=\"out of memory (jobs)\"");
    return 4;
  }
  /* The port first: jobs_start counts crashes and resumes interrupted jobs,
   * which a daemon that then cannot listen must not have done. Requests that
   * come before the workers start only queue (jobs_start skips those). */
  int bad = http_start(&a, why, sizeof why) != 0;
  if (bad) log_event(LOG_ERROR, "startup_failed", "error=\"%s\"", why);
  else if ((bad = jobs_start(a.jobs) != 0)) log_event(LOG_ERROR, "startup_failed", "error=\"cannot start the workers\"");
  if (bad) {
    jobs_stop(a.jobs); /* ends the stream hub's thread, which http_stop joins */
    http_stop(&a);
    jobs_destroy(a.jobs);
    store_close(a.store);
    return 4;
  }
  write_url_file(cfg.data_dir, cfg.host, (int)a.port);
  log_event(LOG_INFO, "listening", "url=http://%s:%d data_dir=%s workers=%d threads_per_job=%d job_memory_mb=%ld auth=%s version=%s",
            cfg.host, (int)a.port, cfg.data_dir, cfg.workers, cfg.threads_per_job, cfg.job_memory_mb,
            cfg.token[0] ? "token" : "none", FDEM_VERSION);

  int sig = 0;
  sigwait(&sigs, &sig);
  log_event(LOG_INFO, "stopping", "signal=%s", sig == SIGINT ? "SIGINT" : "SIGTERM");
  jobs_stop(a.jobs);  /* running jobs checkpoint and return to accepted; streams end */
  http_stop(&a);
  jobs_destroy(a.jobs);
  store_close(a.store);
  log_event(LOG_INFO, "stopped", NULL);
  return 0;
}
