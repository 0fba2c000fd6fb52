/* SHA-256 (FIPS 180-4) of a file, for the artifact list: a client checks
 * what it downloaded. Written here from the standard rather than pulled in
 * from a crypto library for one digest. */
#ifndef FDEMD_SHA256_H
#define FDEMD_SHA256_H

#include <stddef.h>
#include <stdint.h>

typedef struct sha256_ctx {
  uint32_t h[8];
  uint64_t bytes;
  unsigned char block[64];
  size_t fill;
} sha256_ctx;

void sha256_init(sha256_ctx *c);
void sha256_update(sha256_ctx *c, const void *data, size_t len);
void sha256_final(sha256_ctx *c, char hex[65]);
/* Digest and size of a file; 0 or -1 with errno. */
int sha256_file(const char *path, char hex[65], int64_t *size);

#endif
