#include "motion/sha256.h"

#include <openssl/evp.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "motion/regular_file.h"

namespace mugl {

struct Sha256Hasher::Impl {
  EVP_MD_CTX* ctx = nullptr;
};

namespace {

// OpenSSL only fails here on allocation failure or a broken library; neither
// is recoverable, and continuing would produce a wrong digest.
void CheckEvp(int ok, const char* what) {
  if (ok != 1) {
    std::fprintf(stderr, "mugl: OpenSSL %s failed\n", what);
    std::abort();
  }
}

void InitContext(EVP_MD_CTX* ctx) {
  CheckEvp(EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr), "EVP_DigestInit_ex");
}

}  // namespace

Sha256Hasher::Sha256Hasher() : impl_(std::make_unique<Impl>()) {
  impl_->ctx = EVP_MD_CTX_new();
  CheckEvp(impl_->ctx != nullptr ? 1 : 0, "EVP_MD_CTX_new");
  InitContext(impl_->ctx);
}

Sha256Hasher::~Sha256Hasher() { EVP_MD_CTX_free(impl_->ctx); }

void Sha256Hasher::Update(absl::string_view bytes) {
  if (bytes.empty()) return;
  CheckEvp(EVP_DigestUpdate(impl_->ctx, bytes.data(), bytes.size()),
           "EVP_DigestUpdate");
}

std::array<uint8_t, 32> Sha256Hasher::FinishRaw() {
  std::array<uint8_t, 32> digest{};
  unsigned int len = 0;
  CheckEvp(EVP_DigestFinal_ex(impl_->ctx, digest.data(), &len),
           "EVP_DigestFinal_ex");
  CheckEvp(len == digest.size() ? 1 : 0, "SHA-256 digest length");
  InitContext(impl_->ctx);
  return digest;
}

std::string Sha256Hasher::FinishHex() {
  const std::array<uint8_t, 32> digest = FinishRaw();
  return BytesToHex(absl::string_view(
      reinterpret_cast<const char*>(digest.data()), digest.size()));
}

std::string BytesToHex(absl::string_view bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(bytes.size() * 2);
  for (char c : bytes) {
    const auto b = static_cast<unsigned char>(c);
    hex.push_back(kDigits[b >> 4]);
    hex.push_back(kDigits[b & 0xf]);
  }
  return hex;
}

std::string Sha256Hex(absl::string_view bytes) {
  Sha256Hasher hasher;
  hasher.Update(bytes);
  return hasher.FinishHex();
}

absl::StatusOr<std::string> Sha256FileHex(const std::string& path) {
  absl::StatusOr<RegularFileReader> file = RegularFileReader::Open(path);
  if (!file.ok()) return file.status();
  Sha256Hasher hasher;
  std::string buffer(1 << 16, '\0');
  while (true) {
    absl::StatusOr<size_t> n = file->Read(buffer.data(), buffer.size());
    if (!n.ok()) return n.status();
    if (*n == 0) break;
    hasher.Update(absl::string_view(buffer.data(), *n));
  }
  return hasher.FinishHex();
}

}  // namespace mugl
