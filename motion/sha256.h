// SHA-256 digests (OpenSSL EVP) of byte strings and files, as lowercase hex.
// Used by the checkpoint reader and writer, the importer and the info tools;
// any code may call it. The free functions are thread-safe; a Sha256Hasher is
// not synchronised (use one per thread).
#ifndef MUGL_MOTION_SHA256_H_
#define MUGL_MOTION_SHA256_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// Lowercase hex SHA-256 of `bytes` (64 characters).
std::string Sha256Hex(absl::string_view bytes);

// Lowercase hex SHA-256 of the file at `path`, read in chunks (constant
// memory). NotFound if the file does not exist, InvalidArgument if it is not
// a regular file; other I/O failures map from errno.
absl::StatusOr<std::string> Sha256FileHex(const std::string& path);

// Lowercase hex of raw bytes (two characters per byte).
std::string BytesToHex(absl::string_view bytes);

// Incremental SHA-256. Update any number of times, then call one Finish*;
// after that the hasher is reset and may be reused for a new message.
class Sha256Hasher {
 public:
  Sha256Hasher();
  ~Sha256Hasher();
  Sha256Hasher(const Sha256Hasher&) = delete;
  Sha256Hasher& operator=(const Sha256Hasher&) = delete;

  void Update(absl::string_view bytes);
  std::array<uint8_t, 32> FinishRaw();
  std::string FinishHex();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mugl

#endif  // MUGL_MOTION_SHA256_H_
