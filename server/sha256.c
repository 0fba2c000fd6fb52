#include "sha256.h"

#include <nettle/sha2.h>
#include <stdio.h>

int sha256_file(const char *path, char hex[65], int64_t *size)
{
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  struct sha256_ctx c;
  sha256_init(&c);
  unsigned char buf[65536], digest[SHA256_DIGEST_SIZE];
  size_t n;
  int64_t total = 0;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) {
    sha256_update(&c, n, buf);
    total += (int64_t)n;
  }
  int bad = ferror(f);
  fclose(f);
  if (bad) return -1;
  sha256_digest(&c, sizeof digest, digest);
  for (int i = 0; i < SHA256_DIGEST_SIZE; i++) snprintf(hex + 2 * i, 3, "%02x", digest[i]);
  *size = total;
  return 0;
}
