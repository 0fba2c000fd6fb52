#include "fdem/error.h"

#include <stdarg.h>
#include <stdio.h>

static const struct { const char *text; int exit_code; } status_info[] = {
#define FDEM_X_INFO(name, code, text) {text, code},
  FDEM_STATUS_TABLE(FDEM_X_INFO)
#undef FDEM_X_INFO
};

const char *fdem_status_text(fdem_status s)
{
  return (unsigned)s < FDEM_STATUS_COUNT ? status_info[s].text : "unknown status";
}

int fdem_status_exit_code(fdem_status s)
{
  return (unsigned)s < FDEM_STATUS_COUNT ? status_info[s].exit_code : 70;
}

fdem_status fdem_fail(fdem_error *err, fdem_status s, const char *fmt, ...)
{
  if (err && err->status == FDEM_OK) {
    err->status = s;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
  }
  return s;
}

void fdem_error_clear(fdem_error *err)
{
  if (err) {
    err->status = FDEM_OK;
    err->message[0] = '\0';
  }
}
