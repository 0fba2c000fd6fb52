/* SHA-256 of a file, for the artifact list: a client checks what it
 * downloaded. The digest is nettle's (Debian's libnettle). */
#ifndef FDEMD_SHA256_H
#define FDEMD_SHA256_H

#include <stdint.h>

/* Digest (64 lowercase hex digits) and size of a file; 0, or -1 with errno. */
int sha256_file(const char *path, char hex[65], int64_t *size);

#endif
