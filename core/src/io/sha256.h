// SHA-256 of a file (OpenSSL's EVP digest), for provenance and restart checks.
#pragma once

#include <string>

namespace hydrosph {
std::string sha256_file(const std::string& path);
}
