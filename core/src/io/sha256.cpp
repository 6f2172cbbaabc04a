#include "io/sha256.h"

#if defined(HYDROSPH_WITH_OPENSSL)
#include <openssl/evp.h>
#endif

#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

namespace hydrosph {

std::string sha256_file(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!f) throw std::runtime_error("cannot read " + path);
#if !defined(HYDROSPH_WITH_OPENSSL)
  // Built without OpenSSL: a 64-bit FNV-1a digest, labelled so that nobody takes it for
  // SHA-256 (enough to tell cases apart for the restart check; not cryptographic).
  uint64_t hsh = 1469598103934665603ull;
  int ch;
  while ((ch = std::fgetc(f.get())) != EOF) hsh = (hsh ^ uint64_t(ch)) * 1099511628211ull;
  char buf[40];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", (unsigned long long)hsh);
  return buf;
#else
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr);
  std::vector<unsigned char> buf(1 << 20);
  size_t got;
  while ((got = std::fread(buf.data(), 1, buf.size(), f.get())) > 0)
    EVP_DigestUpdate(ctx.get(), buf.data(), got);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned len = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &len);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned i = 0; i < len; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
#endif
}

}  // namespace hydrosph
