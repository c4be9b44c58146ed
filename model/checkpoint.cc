#include "model/checkpoint.h"

#include <torch/types.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "model/torch_guard.h"
#include "motion/file_io.h"
#include "motion/sha256.h"
#include "motion/status_macros.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "tensor data is stored little-endian and copied as is");

namespace mugl {
namespace {

constexpr absl::string_view kMagic("MUGLCKPT", 8);
constexpr size_t kFixedHeaderBytes = 24;  // magic, version, flags, manifest_len
constexpr size_t kTrailerBytes = 32;
constexpr uint64_t kAlignment = 64;
// name_len, dtype, rank, data_offset, data_len: the least an entry can take.
constexpr uint64_t kMinEntryBytes = 4 + 1 + 1 + 8 + 8;
constexpr uint8_t kDtypeFloat32 = 0;
constexpr uint8_t kDtypeInt64 = 1;

// The limits the writer holds itself to, so what it writes can be read back.
const CheckpointLimits kWriteLimits;

uint64_t AlignUp(uint64_t n) {
  return (n + kAlignment - 1) / kAlignment * kAlignment;
}

void PutU8(std::string* out, uint8_t v) {
  out->push_back(static_cast<char>(v));
}
void PutU32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>(v >> (8 * i)));
}
void PutU64(std::string* out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>(v >> (8 * i)));
}

uint64_t LoadLe(absl::string_view bytes) {
  uint64_t v = 0;
  for (size_t i = bytes.size(); i-- > 0;) {
    v = (v << 8) | static_cast<unsigned char>(bytes[i]);
  }
  return v;
}

// Bounds-checked little-endian reads from a byte string.
class ByteReader {
 public:
  explicit ByteReader(absl::string_view bytes, size_t pos = 0)
      : bytes_(bytes), pos_(pos) {}
  size_t pos() const { return pos_; }
  size_t remaining() const { return bytes_.size() - pos_; }

  bool Bytes(uint64_t n, absl::string_view* out) {
    if (n > remaining()) return false;
    *out = bytes_.substr(pos_, n);
    pos_ += n;
    return true;
  }
  template <typename T>
  bool Int(T* out) {
    absl::string_view raw;
    if (!Bytes(sizeof(T), &raw)) return false;
    *out = static_cast<T>(LoadLe(raw));
    return true;
  }

 private:
  absl::string_view bytes_;
  size_t pos_;
};

absl::Status Malformed(absl::string_view message) {
  return absl::InvalidArgumentError(
      absl::StrCat("malformed checkpoint: ", message));
}

absl::Status Truncated() {
  return absl::DataLossError("checkpoint is truncated");
}

size_t ItemSize(uint8_t dtype) { return dtype == kDtypeInt64 ? 8 : 4; }

bool HasControlChars(absl::string_view s) {
  for (char c : s) {
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x20 || b == 0x7f) return true;
  }
  return false;
}

absl::Status CheckTensorName(absl::string_view name, uint64_t max_name_bytes) {
  if (name.empty()) return absl::InvalidArgumentError("empty tensor name");
  if (name.size() > max_name_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "tensor name of ", name.size(), " bytes, more than ", max_name_bytes));
  }
  if (!IsValidUtf8(name) || HasControlChars(name)) {
    return absl::InvalidArgumentError(
        absl::StrCat("tensor name \"", absl::CHexEscape(name),
                     "\" is not UTF-8 text without control characters"));
  }
  return absl::OkStatus();
}

struct TensorEntry {
  absl::string_view name;
  uint8_t dtype = 0;
  std::vector<int64_t> dims;
  uint64_t numel = 0;
  uint64_t data_offset = 0;
  uint64_t data_len = 0;
};

struct Layout {
  Manifest manifest;
  std::vector<TensorEntry> entries;
  absl::string_view data;  // the data section
  std::string content_sha256;
};

// Everything ParseCheckpoint checks, without allocating tensors. The views
// in the result point into `bytes`.
absl::StatusOr<Layout> ParseLayout(absl::string_view bytes,
                                   const CheckpointLimits& limits) {
  if (bytes.size() > limits.max_file_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("checkpoint is ", bytes.size(),
                     " bytes, more than the limit of ", limits.max_file_bytes));
  }
  if (bytes.size() < kMagic.size()) {
    if (kMagic.substr(0, bytes.size()) == bytes) {  // including empty
      return Truncated();
    }
    return absl::InvalidArgumentError("not a MUGL checkpoint (bad magic)");
  }
  if (bytes.substr(0, kMagic.size()) != kMagic) {
    return absl::InvalidArgumentError("not a MUGL checkpoint (bad magic)");
  }
  if (bytes.size() < 12) return Truncated();
  const uint64_t version = LoadLe(bytes.substr(8, 4));
  if (version != kCheckpointFormatVersion) {
    return absl::FailedPreconditionError(
        absl::StrCat("checkpoint format version ", version,
                     ", this build reads ", kCheckpointFormatVersion));
  }
  if (bytes.size() < kFixedHeaderBytes + 8 + kTrailerBytes) return Truncated();

  // The checksum first: past this point every inconsistency was written on
  // purpose (or by a bug), never by truncation or bit rot.
  const absl::string_view body = bytes.substr(0, bytes.size() - kTrailerBytes);
  const absl::string_view trailer = bytes.substr(body.size());
  Sha256Hasher hasher;
  hasher.Update(body);
  const std::array<uint8_t, 32> digest = hasher.FinishRaw();
  const absl::string_view digest_view(
      reinterpret_cast<const char*>(digest.data()), digest.size());
  if (digest_view != trailer) {
    return absl::DataLossError(
        "checkpoint checksum mismatch (corrupt or truncated file)");
  }
  Layout layout;
  layout.content_sha256 = BytesToHex(digest_view);

  const uint64_t flags = LoadLe(bytes.substr(12, 4));
  if (flags != 0) {
    return absl::FailedPreconditionError(absl::StrCat(
        "checkpoint header flags ", flags, ", this build reads only 0"));
  }

  ByteReader reader(body, 16);
  uint64_t manifest_len = 0;
  reader.Int(&manifest_len);  // within the minimum size checked above
  if (manifest_len > limits.max_manifest_bytes) {
    return Malformed(absl::StrCat("manifest_len ", manifest_len,
                                  " exceeds the limit of ",
                                  limits.max_manifest_bytes));
  }
  absl::string_view manifest_text;
  if (!reader.Bytes(manifest_len, &manifest_text)) {
    return Malformed(absl::StrCat("manifest_len ", manifest_len,
                                  " runs past the end of the file"));
  }

  uint64_t tensor_count = 0;
  if (!reader.Int(&tensor_count)) {
    return Malformed("file ends before tensor_count");
  }
  if (tensor_count > limits.max_tensors) {
    return Malformed(absl::StrCat("tensor_count ", tensor_count,
                                  " exceeds the limit of ",
                                  limits.max_tensors));
  }
  if (tensor_count > reader.remaining() / kMinEntryBytes) {
    return Malformed(absl::StrCat("tensor_count ", tensor_count,
                                  " entries cannot fit in the file"));
  }
  layout.entries.reserve(tensor_count);
  std::set<absl::string_view> names;
  for (uint64_t i = 0; i < tensor_count; ++i) {
    const std::string where = absl::StrCat("tensor ", i);
    TensorEntry e;
    uint32_t name_len = 0;
    if (!reader.Int(&name_len)) {
      return Malformed(absl::StrCat(where, ": table runs past the end"));
    }
    if (name_len > limits.max_name_bytes) {
      return Malformed(absl::StrCat(where, ": name_len ", name_len,
                                    " exceeds the limit of ",
                                    limits.max_name_bytes));
    }
    if (!reader.Bytes(name_len, &e.name)) {
      return Malformed(absl::StrCat(where, ": name runs past the end"));
    }
    if (absl::Status s = CheckTensorName(e.name, limits.max_name_bytes);
        !s.ok()) {
      return Malformed(absl::StrCat(where, ": ", s.message()));
    }
    const std::string named = absl::StrCat(where, " (", e.name, ")");
    if (!names.insert(e.name).second) {
      return Malformed(absl::StrCat(named, ": duplicate name"));
    }
    uint8_t rank = 0;
    if (!reader.Int(&e.dtype) || !reader.Int(&rank)) {
      return Malformed(absl::StrCat(named, ": table runs past the end"));
    }
    if (e.dtype != kDtypeFloat32 && e.dtype != kDtypeInt64) {
      return Malformed(absl::StrCat(named, ": unknown dtype ", e.dtype));
    }
    if (limits.max_rank < 0 || rank > limits.max_rank) {
      return Malformed(absl::StrCat(named, ": rank ", rank,
                                    " exceeds the limit of ", limits.max_rank));
    }
    e.dims.resize(rank);
    uint64_t numel = 1;
    for (int d = 0; d < rank; ++d) {
      if (!reader.Int(&e.dims[d])) {
        return Malformed(absl::StrCat(named, ": table runs past the end"));
      }
      if (e.dims[d] < 0) {
        return Malformed(
            absl::StrCat(named, ": negative dimension ", e.dims[d]));
      }
      if (__builtin_mul_overflow(numel, static_cast<uint64_t>(e.dims[d]),
                                 &numel)) {
        return Malformed(absl::StrCat(named, ": element count overflows"));
      }
    }
    uint64_t nbytes = 0;
    if (numel > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) ||
        __builtin_mul_overflow(numel, ItemSize(e.dtype), &nbytes)) {
      return Malformed(absl::StrCat(named, ": element count overflows"));
    }
    e.numel = numel;
    if (!reader.Int(&e.data_offset) || !reader.Int(&e.data_len)) {
      return Malformed(absl::StrCat(named, ": table runs past the end"));
    }
    if (e.data_len != nbytes) {
      return Malformed(absl::StrCat(named, ": data_len ", e.data_len,
                                    " but its shape needs ", nbytes, " bytes"));
    }
    if (e.data_offset % kAlignment != 0) {
      return Malformed(absl::StrCat(named, ": data_offset ", e.data_offset,
                                    " is not a multiple of ", kAlignment));
    }
    layout.entries.push_back(std::move(e));
  }

  const uint64_t data_start = AlignUp(reader.pos());
  if (data_start > body.size()) {
    return Malformed("file ends before the data section");
  }
  absl::string_view padding =
      body.substr(reader.pos(), data_start - reader.pos());
  if (padding.find_first_not_of('\0') != absl::string_view::npos) {
    return Malformed("non-zero padding before the data section");
  }
  layout.data = body.substr(data_start);
  const uint64_t data_size = layout.data.size();

  std::vector<std::pair<uint64_t, size_t>> extents;  // (offset, entry index)
  for (size_t i = 0; i < layout.entries.size(); ++i) {
    const TensorEntry& e = layout.entries[i];
    if (e.data_offset > data_size || e.data_len > data_size - e.data_offset) {
      return Malformed(absl::StrCat(
          "tensor ", i, " (", e.name, "): data [", e.data_offset, ", +",
          e.data_len, ") runs past the data section of ", data_size, " bytes"));
    }
    if (e.data_len > 0) extents.emplace_back(e.data_offset, i);
  }
  std::sort(extents.begin(), extents.end());
  for (size_t k = 1; k < extents.size(); ++k) {
    const TensorEntry& prev = layout.entries[extents[k - 1].second];
    const TensorEntry& cur = layout.entries[extents[k].second];
    if (prev.data_offset + prev.data_len > cur.data_offset) {
      return Malformed(absl::StrCat("data of tensors ", prev.name, " and ",
                                    cur.name, " overlap"));
    }
  }

  MUGL_ASSIGN_OR_RETURN(layout.manifest, ParseManifestJson(manifest_text));
  return layout;
}

absl::StatusOr<StateDict> Materialize(const Layout& layout) {
  return RunTorchGuarded(
      "reading checkpoint tensors", [&]() -> absl::StatusOr<StateDict> {
        StateDict weights;
        weights.reserve(layout.entries.size());
        for (const TensorEntry& e : layout.entries) {
          const auto dtype =
              e.dtype == kDtypeInt64 ? torch::kInt64 : torch::kFloat32;
          torch::Tensor t = torch::empty(
              e.dims, torch::TensorOptions().dtype(dtype).device(torch::kCPU));
          if (e.data_len > 0) {
            std::memcpy(t.data_ptr(), layout.data.data() + e.data_offset,
                        e.data_len);
          }
          weights.emplace_back(std::string(e.name), std::move(t));
        }
        return weights;
      });
}

// Contiguous CPU copies of the weights, for writing.
absl::StatusOr<std::vector<torch::Tensor>> CpuTensors(const StateDict& w) {
  return RunTorchGuarded("preparing checkpoint tensors",
                         [&]() -> absl::StatusOr<std::vector<torch::Tensor>> {
                           std::vector<torch::Tensor> out;
                           out.reserve(w.size());
                           for (const auto& entry : w) {
                             out.push_back(entry.second.to(torch::kCPU)
                                               .resolve_conj()
                                               .resolve_neg()
                                               .contiguous());
                           }
                           return out;
                         });
}

absl::StatusOr<std::string> SerializeValidated(const Checkpoint& checkpoint) {
  MUGL_ASSIGN_OR_RETURN(std::vector<torch::Tensor> tensors,
                        CpuTensors(checkpoint.weights));
  std::string manifest_text;
  try {
    manifest_text = ManifestToJson(checkpoint.manifest)
                        .dump(-1, ' ', /*ensure_ascii=*/false,
                              nlohmann::json::error_handler_t::replace);
  } catch (const std::exception& e) {
    return absl::InternalError(
        absl::StrCat("cannot serialize the manifest: ", e.what()));
  }
  if (manifest_text.size() > kWriteLimits.max_manifest_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest JSON is ", manifest_text.size(),
                     " bytes, more than ", kWriteLimits.max_manifest_bytes));
  }

  std::string out;
  out.append(kMagic.data(), kMagic.size());
  PutU32(&out, kCheckpointFormatVersion);
  PutU32(&out, 0);
  PutU64(&out, manifest_text.size());
  out.append(manifest_text);
  PutU64(&out, tensors.size());
  std::vector<uint64_t> offsets;
  offsets.reserve(tensors.size());
  uint64_t data_size = 0;
  for (size_t i = 0; i < tensors.size(); ++i) {
    const std::string& name = checkpoint.weights[i].first;
    const torch::Tensor& t = tensors[i];
    const uint64_t nbytes = static_cast<uint64_t>(t.numel()) * t.element_size();
    const uint64_t offset = AlignUp(data_size);
    offsets.push_back(offset);
    data_size = offset + nbytes;
    PutU32(&out, static_cast<uint32_t>(name.size()));
    out.append(name);
    PutU8(&out, t.scalar_type() == torch::kInt64 ? kDtypeInt64 : kDtypeFloat32);
    PutU8(&out, static_cast<uint8_t>(t.dim()));
    for (int64_t d : t.sizes()) PutU64(&out, static_cast<uint64_t>(d));
    PutU64(&out, offset);
    PutU64(&out, nbytes);
  }
  const uint64_t data_start = AlignUp(out.size());
  out.resize(data_start + data_size, '\0');
  for (size_t i = 0; i < tensors.size(); ++i) {
    const torch::Tensor& t = tensors[i];
    const size_t nbytes = static_cast<size_t>(t.numel()) * t.element_size();
    if (nbytes > 0) {
      std::memcpy(out.data() + data_start + offsets[i], t.data_ptr(), nbytes);
    }
  }
  Sha256Hasher hasher;
  hasher.Update(out);
  const std::array<uint8_t, 32> digest = hasher.FinishRaw();
  out.append(reinterpret_cast<const char*>(digest.data()), digest.size());
  return out;
}

absl::StatusOr<std::string> SerializeOrError(const Checkpoint& checkpoint) {
  MUGL_RETURN_IF_ERROR(ValidateCheckpoint(checkpoint));
  return RunTorchGuarded("serializing checkpoint",
                         [&] { return SerializeValidated(checkpoint); });
}

}  // namespace

absl::Status ValidateCheckpoint(const Checkpoint& checkpoint) {
  MUGL_RETURN_IF_ERROR(ValidateManifest(checkpoint.manifest));
  const StateDict& w = checkpoint.weights;
  if (w.size() > kWriteLimits.max_tensors) {
    return absl::InvalidArgumentError(
        absl::StrCat(w.size(), " tensors, more than the limit of ",
                     kWriteLimits.max_tensors));
  }
  std::set<absl::string_view> names;
  for (size_t i = 0; i < w.size(); ++i) {
    const std::string& name = w[i].first;
    const torch::Tensor& t = w[i].second;
    if (absl::Status s = CheckTensorName(name, kWriteLimits.max_name_bytes);
        !s.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights[", i, "]: ", s.message()));
    }
    if (!names.insert(name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights[", i, "]: duplicate name ", name));
    }
    if (!t.defined()) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights[", i, "] (", name, "): undefined tensor"));
    }
    if (t.scalar_type() != torch::kFloat32 &&
        t.scalar_type() != torch::kInt64) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights[", i, "] (", name, "): dtype ",
                       std::string(c10::toString(t.scalar_type())),
                       " is not supported (float32 or int64)"));
    }
    if (t.dim() > kWriteLimits.max_rank) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights[", i, "] (", name, "): rank ", t.dim(),
                       " exceeds ", kWriteLimits.max_rank));
    }
    if (t.layout() != torch::kStrided) {
      return absl::InvalidArgumentError(absl::StrCat(
          "weights[", i, "] (", name, "): only dense tensors are supported"));
    }
  }
  return absl::OkStatus();
}

std::string SerializeCheckpoint(const Checkpoint& checkpoint) {
  absl::StatusOr<std::string> bytes = SerializeOrError(checkpoint);
  return bytes.ok() ? *std::move(bytes) : std::string();
}

std::string ContentChecksum(const Checkpoint& checkpoint) {
  const std::string bytes = SerializeCheckpoint(checkpoint);
  if (bytes.size() < kTrailerBytes) return std::string();
  return BytesToHex(
      absl::string_view(bytes).substr(bytes.size() - kTrailerBytes));
}

absl::Status WriteCheckpoint(const std::string& path,
                             const Checkpoint& checkpoint) {
  MUGL_ASSIGN_OR_RETURN(const std::string bytes, SerializeOrError(checkpoint));
  // 0644 less the umask, as checkpoints have always been created.
  return WriteFileAtomically(path, bytes, /*mode=*/0644);
}

absl::StatusOr<Checkpoint> ParseCheckpoint(absl::string_view bytes,
                                           const CheckpointLimits& limits) {
  MUGL_ASSIGN_OR_RETURN(Layout layout, ParseLayout(bytes, limits));
  Checkpoint checkpoint;
  MUGL_ASSIGN_OR_RETURN(checkpoint.weights, Materialize(layout));
  checkpoint.manifest = std::move(layout.manifest);
  return checkpoint;
}

absl::StatusOr<Checkpoint> ReadCheckpoint(const std::string& path,
                                          const CheckpointLimits& limits) {
  MUGL_ASSIGN_OR_RETURN(const std::string bytes,
                        ReadWholeFile(path, limits.max_file_bytes));
  absl::StatusOr<Checkpoint> checkpoint = ParseCheckpoint(bytes, limits);
  if (!checkpoint.ok()) {
    return absl::Status(
        checkpoint.status().code(),
        absl::StrCat(path, ": ", checkpoint.status().message()));
  }
  return checkpoint;
}

absl::StatusOr<CheckpointSummary> InspectCheckpoint(
    const std::string& path, const CheckpointLimits& limits) {
  MUGL_ASSIGN_OR_RETURN(const std::string bytes,
                        ReadWholeFile(path, limits.max_file_bytes));
  absl::StatusOr<Layout> layout = ParseLayout(bytes, limits);
  if (!layout.ok()) {
    return absl::Status(layout.status().code(),
                        absl::StrCat(path, ": ", layout.status().message()));
  }
  CheckpointSummary summary;
  summary.content_sha256 = layout->content_sha256;
  summary.file_sha256 = Sha256Hex(bytes);
  for (const TensorEntry& e : layout->entries)
    summary.num_parameters += e.numel;
  summary.num_tensors = layout->entries.size();
  summary.manifest = std::move(layout->manifest);
  return summary;
}

}  // namespace mugl
