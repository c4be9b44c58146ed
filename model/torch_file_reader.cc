#include "model/torch_file_reader.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "model/pickle_reader.h"
#include "model/torch_guard.h"
#include "motion/file_io.h"
#include "motion/npy.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

using Kind = PickleObject::Kind;

// The storage classes a file may name, and what they hold.
struct StorageType {
  const char* name;  // attribute of module torch
  c10::ScalarType dtype;
  size_t itemsize;
};
constexpr StorageType kStorageTypes[] = {
    {"FloatStorage", c10::ScalarType::Float, 4},
    {"DoubleStorage", c10::ScalarType::Double, 8},
    {"HalfStorage", c10::ScalarType::Half, 2},
    {"BFloat16Storage", c10::ScalarType::BFloat16, 2},
    {"LongStorage", c10::ScalarType::Long, 8},
    {"IntStorage", c10::ScalarType::Int, 4},
    {"ShortStorage", c10::ScalarType::Short, 2},
    {"CharStorage", c10::ScalarType::Char, 1},
    {"ByteStorage", c10::ScalarType::Byte, 1},
};

constexpr size_t kMaxDims = 64;
// Output tensors may add up to at most this many bytes per byte of input.
constexpr uint64_t kMaxOutputPerInputByte = 8;

// torch/serialization.py MAGIC_NUMBER 0x1950a86a20f9469cfc6c as LONG1 bytes.
constexpr char kMagicLe[] = "\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8\x50\x19";
constexpr int64_t kProtocolVersion = 1001;

std::vector<std::pair<std::string, std::string>> AllowedGlobals() {
  std::vector<std::pair<std::string, std::string>> out = {
      {"collections", "OrderedDict"},
      {"torch._utils", "_rebuild_tensor_v2"},
  };
  for (const StorageType& t : kStorageTypes) out.push_back({"torch", t.name});
  return out;
}

absl::Status Bad(absl::string_view what) {
  return absl::InvalidArgumentError(what);
}

absl::Status WithPrefix(absl::string_view prefix, const absl::Status& status) {
  return absl::Status(status.code(), absl::StrCat(prefix, status.message()));
}

uint64_t Le(absl::string_view bytes, size_t pos, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; ++i) {
    v |= uint64_t{static_cast<unsigned char>(bytes[pos + i])} << (8 * i);
  }
  return v;
}

absl::StatusOr<int64_t> AsInt(const PickleObject* obj, absl::string_view what) {
  if (obj->kind != Kind::kInt) {
    return Bad(absl::StrCat(what, " is a ", PickleKindName(obj->kind),
                            ", expected an int"));
  }
  return obj->int_value;
}

absl::StatusOr<std::vector<int64_t>> AsIntTuple(const PickleObject* obj,
                                                absl::string_view what) {
  if (obj->kind != Kind::kTuple) {
    return Bad(absl::StrCat(what, " is a ", PickleKindName(obj->kind),
                            ", expected a tuple"));
  }
  if (obj->items.size() > kMaxDims) {
    return Bad(absl::StrCat(what, " has ", obj->items.size(),
                            " dimensions, more than ", kMaxDims));
  }
  std::vector<int64_t> out;
  out.reserve(obj->items.size());
  for (const PickleObject* item : obj->items) {
    MUGL_ASSIGN_OR_RETURN(int64_t v, AsInt(item, what));
    if (v < 0) return Bad(absl::StrCat(what, " has a negative entry ", v));
    out.push_back(v);
  }
  return out;
}

struct Storage {
  std::string key;
  const StorageType* type = nullptr;
  int64_t numel = 0;       // as declared in the persistent id
  absl::string_view data;  // numel * itemsize bytes, once located
  bool located = false;
};

struct TensorSpec {
  std::string name;
  size_t storage = 0;  // index into the storages
  int64_t offset = 0;  // in elements
  std::vector<int64_t> sizes;
  std::vector<int64_t> strides;
  int64_t numel = 0;
  bool contiguous = true;
};

// Interprets an unpickled state dict (a dict or OrderedDict of str ->
// torch._utils._rebuild_tensor_v2(...)) and, once the caller has located
// every storage's bytes, makes the tensors. Shared by both formats, which
// differ only in their persistent ids and in where the storages' bytes are.
class StateDictBuilder {
 public:
  // `legacy`: persistent ids are ('storage', class, key, location, numel,
  // view_metadata); otherwise (zip) the same without view_metadata.
  // `input_bytes` bounds the output (kMaxOutputPerInputByte).
  StateDictBuilder(bool legacy, size_t input_bytes)
      : legacy_(legacy), input_bytes_(input_bytes) {}

  absl::Status ReadStateDict(const PickleObject& dict);

  std::vector<Storage>& storages() { return storages_; }
  // Index into storages() of the storage with `key`, or -1.
  int64_t FindStorage(const std::string& key) const {
    auto it = storage_by_key_.find(key);
    return it == storage_by_key_.end() ? -1 : static_cast<int64_t>(it->second);
  }

  // Requires every storage to be located.
  absl::StatusOr<StateDict> MakeTensors() const;

 private:
  absl::StatusOr<TensorSpec> ReadTensor(const std::string& name,
                                        const PickleObject& value);
  absl::StatusOr<size_t> ReadStorage(const std::string& name,
                                     const PickleObject& pid);

  const bool legacy_;
  const size_t input_bytes_;
  std::vector<Storage> storages_;
  absl::flat_hash_map<std::string, size_t> storage_by_key_;
  std::vector<TensorSpec> tensors_;
  uint64_t output_bytes_ = 0;  // total size of tensors_
};

absl::StatusOr<size_t> StateDictBuilder::ReadStorage(const std::string& name,
                                                     const PickleObject& pid) {
  const std::string what = absl::StrCat("entry '", name, "': storage id");
  const size_t arity = legacy_ ? 6 : 5;
  if (pid.kind != Kind::kTuple || pid.items.size() != arity) {
    return Bad(absl::StrCat(what, " is not a ", arity, "-tuple"));
  }
  const auto& f = pid.items;
  if (!f[0]->IsStr("storage")) {
    return Bad(absl::StrCat(what, " does not start with 'storage'"));
  }
  const StorageType* type = nullptr;
  for (const StorageType& t : kStorageTypes) {
    if (f[1]->IsGlobal("torch", t.name)) type = &t;
  }
  if (type == nullptr) {
    return Bad(absl::StrCat(what, " has no known storage class"));
  }
  if (f[2]->kind != Kind::kStr) return Bad(absl::StrCat(what, ": key not str"));
  if (f[3]->kind != Kind::kStr) {
    return Bad(absl::StrCat(what, ": location is not a str"));
  }
  MUGL_ASSIGN_OR_RETURN(int64_t numel, AsInt(f[4], what + " numel"));
  if (numel < 0) return Bad(absl::StrCat(what, " has negative numel"));
  if (legacy_ && f[5]->kind != Kind::kNone) {
    return Bad(absl::StrCat(what, " is a storage view, which is unsupported"));
  }
  const std::string& key = f[2]->str;
  auto [it, inserted] = storage_by_key_.try_emplace(key, storages_.size());
  if (inserted) {
    Storage storage;
    storage.key = key;
    storage.type = type;
    storage.numel = numel;
    storages_.push_back(std::move(storage));
  } else {
    const Storage& seen = storages_[it->second];
    if (seen.type != type || seen.numel != numel) {
      return Bad(absl::StrCat(what, ": storage '", key,
                              "' was declared before with another type or "
                              "size"));
    }
  }
  return it->second;
}

absl::StatusOr<TensorSpec> StateDictBuilder::ReadTensor(
    const std::string& name, const PickleObject& value) {
  const std::string what = absl::StrCat("entry '", name, "'");
  if (value.kind != Kind::kReduce ||
      !value.items[0]->IsGlobal("torch._utils", "_rebuild_tensor_v2")) {
    return Bad(absl::StrCat(what, " is not a tensor (a ",
                            PickleKindName(value.kind), ")"));
  }
  // (storage, offset, size, stride, requires_grad, backward_hooks[,
  // metadata]); newer PyTorch adds metadata only when there is some.
  const PickleObject& args = *value.items[1];
  if (args.items.size() != 6 && args.items.size() != 7) {
    return Bad(absl::StrCat(what, ": _rebuild_tensor_v2 has ",
                            args.items.size(), " arguments, expected 6 or 7"));
  }
  const auto& a = args.items;
  if (a[0]->kind != Kind::kPersistentId) {
    return Bad(absl::StrCat(what, ": storage is not a persistent id"));
  }
  TensorSpec spec;
  spec.name = name;
  MUGL_ASSIGN_OR_RETURN(spec.storage, ReadStorage(name, *a[0]->items[0]));
  MUGL_ASSIGN_OR_RETURN(spec.offset, AsInt(a[1], what + " storage offset"));
  if (spec.offset < 0) return Bad(absl::StrCat(what, ": negative offset"));
  MUGL_ASSIGN_OR_RETURN(spec.sizes, AsIntTuple(a[2], what + " size"));
  MUGL_ASSIGN_OR_RETURN(spec.strides, AsIntTuple(a[3], what + " stride"));
  if (spec.sizes.size() != spec.strides.size()) {
    return Bad(absl::StrCat(what, ": size and stride lengths differ"));
  }
  if (a[4]->kind != Kind::kBool) {
    return Bad(absl::StrCat(what, ": requires_grad is not a bool"));
  }
  if (a[5]->kind != Kind::kDict || !a[5]->entries.empty()) {
    return Bad(absl::StrCat(what, ": backward hooks are not an empty dict"));
  }
  if (a.size() == 7 && a[6]->kind != Kind::kNone &&
      !(a[6]->kind == Kind::kDict && a[6]->entries.empty())) {
    return Bad(absl::StrCat(what, ": tensor metadata is unsupported"));
  }

  // numel, the last element's index and contiguity, without overflow.
  const int64_t storage_numel = storages_[spec.storage].numel;
  int64_t numel = 1;
  for (int64_t size : spec.sizes) {
    if (__builtin_mul_overflow(numel, size, &numel)) {
      return Bad(absl::StrCat(what, ": number of elements overflows"));
    }
  }
  int64_t last = spec.offset;
  int64_t expected_stride = 1;  // cannot overflow: bounded by numel
  for (size_t d = spec.sizes.size(); numel > 0 && d-- > 0;) {
    const int64_t size = spec.sizes[d];
    int64_t step;
    if (__builtin_mul_overflow(size - 1, spec.strides[d], &step) ||
        __builtin_add_overflow(last, step, &last)) {
      return Bad(absl::StrCat(what, ": extent overflows"));
    }
    if (size != 1 && spec.strides[d] != expected_stride) {
      spec.contiguous = false;
    }
    expected_stride *= size;
  }
  spec.numel = numel;
  if (numel == 0) {
    spec.contiguous = true;
    if (spec.offset > storage_numel) {
      return Bad(absl::StrCat(what, ": offset ", spec.offset,
                              " is past its storage of ", storage_numel));
    }
  } else if (last >= storage_numel) {
    return Bad(absl::StrCat(what, ": reaches element ", last,
                            " of a storage of ", storage_numel));
  }
  // Stride 0 could make a small storage expand into a huge tensor.
  if (numel > storage_numel) {
    return Bad(absl::StrCat(what, " has ", numel,
                            " elements, more than its storage's ",
                            storage_numel));
  }
  return spec;
}

absl::Status StateDictBuilder::ReadStateDict(const PickleObject& dict) {
  if (dict.kind != Kind::kDict) {
    return Bad(absl::StrCat("the saved object is a ", PickleKindName(dict.kind),
                            ", not a state dict"));
  }
  for (const auto& [key, value] : dict.entries) {
    if (key->kind != Kind::kStr) {
      return Bad(absl::StrCat("state dict has a key of type ",
                              PickleKindName(key->kind)));
    }
    MUGL_ASSIGN_OR_RETURN(TensorSpec spec, ReadTensor(key->str, *value));
    // Entries may share a storage; cap what they add up to, so that a small
    // file cannot make huge output. The storages are not yet known to fit in
    // the file, so bound numel first to keep the product from overflowing.
    const size_t itemsize = storages_[spec.storage].type->itemsize;
    const uint64_t tensor_bytes = static_cast<uint64_t>(spec.numel) * itemsize;
    if (spec.numel > static_cast<int64_t>(input_bytes_) ||
        tensor_bytes > kMaxOutputPerInputByte * input_bytes_ - output_bytes_) {
      return Bad(absl::StrCat("the tensors add up to more than ",
                              kMaxOutputPerInputByte,
                              " times the size of the file"));
    }
    output_bytes_ += tensor_bytes;
    tensors_.push_back(std::move(spec));
  }
  return absl::OkStatus();
}

absl::StatusOr<StateDict> StateDictBuilder::MakeTensors() const {
  for (const Storage& storage : storages_) {
    if (!storage.located) {
      return Bad(absl::StrCat("storage '", storage.key, "' has no data"));
    }
  }
  return RunTorchGuarded("making tensors", [&]() -> absl::StatusOr<StateDict> {
    StateDict out;
    out.reserve(tensors_.size());
    // Whole storages, made only for tensors that are not contiguous.
    absl::flat_hash_map<size_t, torch::Tensor> storage_tensors;
    for (const TensorSpec& spec : tensors_) {
      const Storage& storage = storages_[spec.storage];
      const auto options =
          torch::TensorOptions().dtype(storage.type->dtype).device(torch::kCPU);
      torch::Tensor tensor;
      if (spec.contiguous) {
        tensor = torch::empty(spec.sizes, options);
        if (spec.numel > 0) {
          std::memcpy(
              tensor.data_ptr(),
              storage.data.data() + spec.offset * storage.type->itemsize,
              spec.numel * storage.type->itemsize);
        }
      } else {
        torch::Tensor& whole = storage_tensors[spec.storage];
        if (!whole.defined()) {
          whole = torch::empty({storage.numel}, options);
          std::memcpy(whole.data_ptr(), storage.data.data(),
                      storage.data.size());
        }
        tensor = whole.as_strided(spec.sizes, spec.strides, spec.offset)
                     .clone(at::MemoryFormat::Contiguous);
      }
      out.emplace_back(spec.name, std::move(tensor));
    }
    return out;
  });
}

// --- The legacy format. ---

absl::Status CheckLegacyHeader(PickleReader& reader, absl::string_view bytes,
                               size_t* pos) {
  MUGL_ASSIGN_OR_RETURN(const PickleObject* magic, reader.Load(bytes, pos));
  if (magic->kind != Kind::kBigInt ||
      magic->str != absl::string_view(kMagicLe, sizeof(kMagicLe) - 1)) {
    return Bad("first pickle is not torch.save's magic number");
  }
  MUGL_ASSIGN_OR_RETURN(const PickleObject* version, reader.Load(bytes, pos));
  if (version->kind != Kind::kInt || version->int_value != kProtocolVersion) {
    return Bad(absl::StrCat("protocol version is not ", kProtocolVersion));
  }
  MUGL_ASSIGN_OR_RETURN(const PickleObject* sys_info, reader.Load(bytes, pos));
  if (sys_info->kind != Kind::kDict) {
    return Bad("system information is not a dict");
  }
  const PickleObject* little = FindPickleDictStr(*sys_info, "little_endian");
  if (little != nullptr &&
      !(little->kind == Kind::kBool && little->bool_value)) {
    return Bad("the file was saved big-endian, which is unsupported");
  }
  return absl::OkStatus();
}

// After the pickles: for each key of the list, an 8-byte element count and
// the elements.
absl::Status LocateLegacyStorages(const PickleObject& keys,
                                  absl::string_view bytes, size_t pos,
                                  StateDictBuilder& builder) {
  if (keys.kind != Kind::kList) return Bad("storage key list is not a list");
  for (const PickleObject* key : keys.items) {
    if (key->kind != Kind::kStr) return Bad("a storage key is not a str");
    const int64_t index = builder.FindStorage(key->str);
    if (index < 0) {
      return Bad(absl::StrCat("storage '", key->str, "' is not used"));
    }
    Storage& storage = builder.storages()[index];
    if (storage.located) {
      return Bad(absl::StrCat("storage '", key->str, "' is listed twice"));
    }
    const size_t left = bytes.size() - pos;
    if (left < 8) {
      return Bad(absl::StrCat("truncated: storage '", key->str,
                              "' has no element count"));
    }
    const uint64_t count = Le(bytes, pos, 8);
    pos += 8;
    if (count != static_cast<uint64_t>(storage.numel)) {
      return Bad(absl::StrCat("storage '", key->str, "' holds ", count,
                              " elements but was declared with ",
                              storage.numel));
    }
    if (count > (left - 8) / storage.type->itemsize) {
      return Bad(absl::StrCat("truncated: storage '", key->str, "' of ", count,
                              " elements needs more than the ", left - 8,
                              " bytes left"));
    }
    const size_t num_bytes = count * storage.type->itemsize;
    storage.data = bytes.substr(pos, num_bytes);
    storage.located = true;
    pos += num_bytes;
  }
  if (pos != bytes.size()) {
    return Bad(absl::StrCat(bytes.size() - pos,
                            " unexpected bytes after the last storage"));
  }
  return absl::OkStatus();
}

absl::StatusOr<StateDict> ParseLegacy(absl::string_view bytes) {
  PickleReader reader(AllowedGlobals());
  size_t pos = 0;
  MUGL_RETURN_IF_ERROR(CheckLegacyHeader(reader, bytes, &pos));
  MUGL_ASSIGN_OR_RETURN(const PickleObject* dict, reader.Load(bytes, &pos));
  StateDictBuilder builder(/*legacy=*/true, bytes.size());
  MUGL_RETURN_IF_ERROR(builder.ReadStateDict(*dict));
  MUGL_ASSIGN_OR_RETURN(const PickleObject* keys, reader.Load(bytes, &pos));
  MUGL_RETURN_IF_ERROR(LocateLegacyStorages(*keys, bytes, pos, builder));
  return builder.MakeTensors();
}

// --- The zip format: records "<archive>/data.pkl" and
// "<archive>/data/<storage key>", stored uncompressed. ---

struct ZipRecord {
  absl::string_view name;
  absl::string_view data;
  uint32_t crc = 0;
};

// The records of a zip archive (not Zip64, stored only), all bounds-checked.
absl::StatusOr<std::vector<ZipRecord>> ReadZipDirectory(
    absl::string_view bytes) {
  constexpr size_t kEndSize = 22;
  if (bytes.size() < kEndSize) return Bad("too short for a zip archive");
  // The end record is followed by its comment of at most 64 KiB.
  size_t end = absl::string_view::npos;
  const size_t lowest = bytes.size() - kEndSize -
                        std::min<size_t>(bytes.size() - kEndSize, 0xffff);
  for (size_t p = bytes.size() - kEndSize + 1; p-- > lowest;) {
    if (Le(bytes, p, 4) == 0x06054b50 &&
        p + kEndSize + Le(bytes, p + 20, 2) == bytes.size()) {
      end = p;
      break;
    }
  }
  if (end == absl::string_view::npos) {
    return Bad("no zip end-of-central-directory record (truncated?)");
  }
  const uint64_t count = Le(bytes, end + 10, 2);
  const uint64_t dir_size = Le(bytes, end + 12, 4);
  const uint64_t dir_offset = Le(bytes, end + 16, 4);
  if (Le(bytes, end + 4, 2) != 0 || Le(bytes, end + 6, 2) != 0 ||
      Le(bytes, end + 8, 2) != count) {
    return Bad("multi-disk zip archives are unsupported");
  }
  if (count == 0xffff || dir_size == 0xffffffff || dir_offset == 0xffffffff) {
    return Bad("Zip64 archives (4 GiB or more) are unsupported");
  }
  if (dir_offset > end || dir_size > end - dir_offset) {
    return Bad("zip central directory is out of bounds");
  }
  std::vector<ZipRecord> records;
  records.reserve(count);
  size_t p = dir_offset;
  const size_t dir_end = dir_offset + dir_size;
  for (uint64_t i = 0; i < count; ++i) {
    if (dir_end - p < 46 || Le(bytes, p, 4) != 0x02014b50) {
      return Bad("zip central directory is truncated or corrupt");
    }
    const uint64_t flags = Le(bytes, p + 8, 2);
    const uint64_t method = Le(bytes, p + 10, 2);
    const uint64_t crc = Le(bytes, p + 16, 4);
    const uint64_t size = Le(bytes, p + 20, 4);
    const uint64_t name_len = Le(bytes, p + 28, 2);
    const uint64_t extra_len = Le(bytes, p + 30, 2);
    const uint64_t comment_len = Le(bytes, p + 32, 2);
    const uint64_t local = Le(bytes, p + 42, 4);
    if (dir_end - p - 46 < name_len + extra_len + comment_len) {
      return Bad("zip central directory is truncated");
    }
    ZipRecord record;
    record.name = bytes.substr(p + 46, name_len);
    record.crc = static_cast<uint32_t>(crc);
    const std::string shown(record.name.substr(0, 200));
    if (flags & 1) {
      return Bad(absl::StrCat("zip record '", shown, "' is encrypted"));
    }
    if (method != 0 || Le(bytes, p + 24, 4) != size) {
      return Bad(absl::StrCat("zip record '", shown,
                              "' is compressed; only stored records are "
                              "supported"));
    }
    if (size == 0xffffffff || local == 0xffffffff) {
      return Bad("Zip64 archives (4 GiB or more) are unsupported");
    }
    // The local header, its own name and extra field, then the data; all
    // before the central directory.
    if (local > dir_offset || dir_offset - local < 30 ||
        Le(bytes, local, 4) != 0x04034b50) {
      return Bad(absl::StrCat("zip record '", shown, "' has no local header"));
    }
    const uint64_t data_start =
        local + 30 + Le(bytes, local + 26, 2) + Le(bytes, local + 28, 2);
    if (data_start > dir_offset || size > dir_offset - data_start) {
      return Bad(absl::StrCat("zip record '", shown, "' is out of bounds"));
    }
    record.data = bytes.substr(data_start, size);
    records.push_back(record);
    p += 46 + name_len + extra_len + comment_len;
  }
  return records;
}

absl::StatusOr<StateDict> ParseZip(absl::string_view bytes) {
  MUGL_ASSIGN_OR_RETURN(std::vector<ZipRecord> records,
                        ReadZipDirectory(bytes));
  if (records.empty()) return Bad("the zip archive is empty");
  // As LibTorch does: the archive's name is the first record's top folder.
  const size_t slash = records[0].name.find('/');
  if (slash == absl::string_view::npos) {
    return Bad("the first zip record is not in a folder");
  }
  const std::string prefix(records[0].name.substr(0, slash + 1));
  absl::flat_hash_map<absl::string_view, const ZipRecord*> by_name;
  for (const ZipRecord& record : records) {
    if (!by_name.try_emplace(record.name, &record).second) {
      return Bad(absl::StrCat("zip record '", record.name.substr(0, 200),
                              "' is repeated"));
    }
  }
  // The record `name` under the archive's folder, CRC-checked; or nullptr.
  auto find = [&](const std::string& name,
                  const ZipRecord** out) -> absl::Status {
    auto it = by_name.find(prefix + name);
    *out = it == by_name.end() ? nullptr : it->second;
    if (*out != nullptr && ZipCrc32((*out)->data) != (*out)->crc) {
      return Bad(absl::StrCat("zip record '", prefix, name,
                              "' fails its CRC-32 check"));
    }
    return absl::OkStatus();
  };

  const ZipRecord* byteorder;
  MUGL_RETURN_IF_ERROR(find("byteorder", &byteorder));
  if (byteorder != nullptr && byteorder->data != "little") {
    return Bad("the file was saved big-endian, which is unsupported");
  }
  const ZipRecord* pickle;
  MUGL_RETURN_IF_ERROR(find("data.pkl", &pickle));
  if (pickle == nullptr) return Bad(absl::StrCat("no ", prefix, "data.pkl"));
  PickleReader reader(AllowedGlobals());
  size_t pos = 0;
  absl::StatusOr<const PickleObject*> dict = reader.Load(pickle->data, &pos);
  if (!dict.ok()) return WithPrefix("data.pkl: ", dict.status());
  if (pos != pickle->data.size()) {
    return Bad("data.pkl has bytes after its STOP opcode");
  }
  StateDictBuilder builder(/*legacy=*/false, bytes.size());
  MUGL_RETURN_IF_ERROR(builder.ReadStateDict(**dict));
  for (Storage& storage : builder.storages()) {
    const ZipRecord* record;
    MUGL_RETURN_IF_ERROR(find("data/" + storage.key, &record));
    if (record == nullptr) continue;  // MakeTensors() reports it
    const uint64_t itemsize = storage.type->itemsize;
    if (record->data.size() % itemsize != 0 ||
        record->data.size() / itemsize !=
            static_cast<uint64_t>(storage.numel)) {
      return Bad(absl::StrCat("storage '", storage.key, "' holds ",
                              record->data.size(), " bytes, not ",
                              storage.numel, " elements of ", itemsize));
    }
    storage.data = record->data;
    storage.located = true;
  }
  return builder.MakeTensors();
}

}  // namespace

absl::StatusOr<StateDict> ParseTorchStateDict(absl::string_view bytes) {
  if (absl::StartsWith(bytes, absl::string_view("PK\3\4", 4))) {
    absl::StatusOr<StateDict> out = ParseZip(bytes);
    if (!out.ok()) return WithPrefix("zip torch file: ", out.status());
    return out;
  }
  if (absl::StartsWith(bytes, "\x80\x02")) {
    absl::StatusOr<StateDict> out = ParseLegacy(bytes);
    if (!out.ok()) return WithPrefix("legacy torch file: ", out.status());
    return out;
  }
  return absl::InvalidArgumentError(
      "not a PyTorch file (neither a zip archive nor a protocol-2 pickle)");
}

absl::StatusOr<StateDict> ReadTorchStateDict(const std::string& path) {
  MUGL_ASSIGN_OR_RETURN(const std::string bytes,
                        ReadWholeFile(path, kNoFileSizeLimit));
  absl::StatusOr<StateDict> result = ParseTorchStateDict(bytes);
  if (!result.ok())
    return WithPrefix(absl::StrCat(path, ": "), result.status());
  return result;
}

}  // namespace mugl
