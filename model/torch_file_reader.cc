#include "model/torch_file_reader.h"

#include <torch/serialize.h>
#include <torch/torch.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "model/pickle_reader.h"
#include "model/status_macros.h"
#include "model/torch_guard.h"

namespace mugl {
namespace {

using Kind = PickleObject::Kind;

// The storage classes a legacy file may name, and what they hold.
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

struct Storage {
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

absl::Status Bad(absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("legacy torch file: ", what));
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

// Everything read from the pickles, before any tensor is made.
class LegacyParser {
 public:
  explicit LegacyParser(absl::string_view bytes)
      : bytes_(bytes), reader_(AllowedGlobals()) {}

  absl::StatusOr<StateDict> Parse();

 private:
  static std::vector<std::pair<std::string, std::string>> AllowedGlobals() {
    std::vector<std::pair<std::string, std::string>> out = {
        {"collections", "OrderedDict"},
        {"torch._utils", "_rebuild_tensor_v2"},
    };
    for (const StorageType& t : kStorageTypes) out.push_back({"torch", t.name});
    return out;
  }

  absl::Status CheckHeader();
  absl::Status ReadStateDict(const PickleObject& dict);
  absl::StatusOr<TensorSpec> ReadTensor(const std::string& name,
                                        const PickleObject& value);
  absl::StatusOr<size_t> ReadStorage(const std::string& name,
                                     const PickleObject& pid);
  absl::Status LocateStorages(const PickleObject& keys);
  absl::StatusOr<StateDict> MakeTensors();

  absl::string_view bytes_;
  size_t pos_ = 0;
  PickleReader reader_;
  std::vector<Storage> storages_;
  absl::flat_hash_map<std::string, size_t> storage_by_key_;
  std::vector<TensorSpec> tensors_;
  uint64_t output_bytes_ = 0;  // total size of tensors_
};

absl::Status LegacyParser::CheckHeader() {
  MUGL_ASSIGN_OR_RETURN(const PickleObject* magic, reader_.Load(bytes_, &pos_));
  if (magic->kind != Kind::kBigInt ||
      magic->str != absl::string_view(kMagicLe, sizeof(kMagicLe) - 1)) {
    return Bad("first pickle is not torch.save's magic number");
  }
  MUGL_ASSIGN_OR_RETURN(const PickleObject* version,
                        reader_.Load(bytes_, &pos_));
  if (version->kind != Kind::kInt || version->int_value != kProtocolVersion) {
    return Bad(absl::StrCat("protocol version is not ", kProtocolVersion));
  }
  MUGL_ASSIGN_OR_RETURN(const PickleObject* sys_info,
                        reader_.Load(bytes_, &pos_));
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

absl::StatusOr<size_t> LegacyParser::ReadStorage(const std::string& name,
                                                 const PickleObject& pid) {
  const std::string what = absl::StrCat("entry '", name, "': storage id");
  if (pid.kind != Kind::kTuple || pid.items.size() != 6) {
    return Bad(absl::StrCat(what, " is not a 6-tuple"));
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
  if (f[5]->kind != Kind::kNone) {
    return Bad(absl::StrCat(what, " is a storage view, which is unsupported"));
  }
  const std::string& key = f[2]->str;
  auto [it, inserted] = storage_by_key_.try_emplace(key, storages_.size());
  if (inserted) {
    Storage storage;
    storage.type = type;
    storage.numel = numel;
    storages_.push_back(storage);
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

absl::StatusOr<TensorSpec> LegacyParser::ReadTensor(const std::string& name,
                                                    const PickleObject& value) {
  const std::string what = absl::StrCat("entry '", name, "'");
  if (value.kind != Kind::kReduce ||
      !value.items[0]->IsGlobal("torch._utils", "_rebuild_tensor_v2")) {
    return Bad(absl::StrCat(what, " is not a tensor (a ",
                            PickleKindName(value.kind), ")"));
  }
  const PickleObject& args = *value.items[1];
  if (args.items.size() != 6) {
    return Bad(absl::StrCat(what, ": _rebuild_tensor_v2 has ",
                            args.items.size(), " arguments, expected 6"));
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

absl::Status LegacyParser::ReadStateDict(const PickleObject& dict) {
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
    // Entries may share a storage; cap what they add up to, so a small file
    // cannot make huge output. numel * itemsize <= storage bytes cannot
    // overflow once the storage is known to fit in the file (checked later),
    // but it is checked here first, so use saturating arithmetic.
    const size_t itemsize = storages_[spec.storage].type->itemsize;
    const uint64_t tensor_bytes = static_cast<uint64_t>(spec.numel) * itemsize;
    if (spec.numel > static_cast<int64_t>(bytes_.size()) ||
        tensor_bytes > kMaxOutputPerInputByte * bytes_.size() - output_bytes_) {
      return Bad(absl::StrCat("the tensors add up to more than ",
                              kMaxOutputPerInputByte,
                              " times the size of the file"));
    }
    output_bytes_ += tensor_bytes;
    tensors_.push_back(std::move(spec));
  }
  return absl::OkStatus();
}

absl::Status LegacyParser::LocateStorages(const PickleObject& keys) {
  if (keys.kind != Kind::kList) return Bad("storage key list is not a list");
  for (const PickleObject* key : keys.items) {
    if (key->kind != Kind::kStr) return Bad("a storage key is not a str");
    auto it = storage_by_key_.find(key->str);
    if (it == storage_by_key_.end()) {
      return Bad(absl::StrCat("storage '", key->str, "' is not used"));
    }
    Storage& storage = storages_[it->second];
    if (storage.located) {
      return Bad(absl::StrCat("storage '", key->str, "' is listed twice"));
    }
    const size_t left = bytes_.size() - pos_;
    if (left < 8) {
      return Bad(absl::StrCat("truncated: storage '", key->str,
                              "' has no element count"));
    }
    uint64_t count = 0;
    for (int i = 0; i < 8; ++i) {
      count |= uint64_t{static_cast<unsigned char>(bytes_[pos_ + i])}
               << (8 * i);
    }
    pos_ += 8;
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
    storage.data = bytes_.substr(pos_, num_bytes);
    storage.located = true;
    pos_ += num_bytes;
  }
  for (const auto& [key, index] : storage_by_key_) {
    if (!storages_[index].located) {
      return Bad(absl::StrCat("storage '", key, "' has no data"));
    }
  }
  if (pos_ != bytes_.size()) {
    return Bad(absl::StrCat(bytes_.size() - pos_,
                            " unexpected bytes after the last storage"));
  }
  return absl::OkStatus();
}

absl::StatusOr<StateDict> LegacyParser::MakeTensors() {
  return RunTorchGuarded(
      "legacy torch file", [&]() -> absl::StatusOr<StateDict> {
        StateDict out;
        out.reserve(tensors_.size());
        // Whole storages, made only for tensors that are not contiguous.
        absl::flat_hash_map<size_t, torch::Tensor> storage_tensors;
        for (const TensorSpec& spec : tensors_) {
          const Storage& storage = storages_[spec.storage];
          const auto options = torch::TensorOptions()
                                   .dtype(storage.type->dtype)
                                   .device(torch::kCPU);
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

absl::StatusOr<StateDict> LegacyParser::Parse() {
  MUGL_RETURN_IF_ERROR(CheckHeader());
  MUGL_ASSIGN_OR_RETURN(const PickleObject* dict, reader_.Load(bytes_, &pos_));
  MUGL_RETURN_IF_ERROR(ReadStateDict(*dict));
  MUGL_ASSIGN_OR_RETURN(const PickleObject* keys, reader_.Load(bytes_, &pos_));
  MUGL_RETURN_IF_ERROR(LocateStorages(*keys));
  return MakeTensors();
}

absl::StatusOr<StateDict> ParseZip(absl::string_view bytes) {
  return RunTorchGuarded("zip torch file", [&]() -> absl::StatusOr<StateDict> {
    const std::vector<char> buffer(bytes.begin(), bytes.end());
    const c10::IValue root = torch::pickle_load(buffer);
    if (!root.isGenericDict()) {
      return absl::InvalidArgumentError(
          absl::StrCat("zip torch file: the saved object is a ", root.tagKind(),
                       ", not a dict of tensors"));
    }
    StateDict out;
    for (const auto& entry : root.toGenericDict()) {
      if (!entry.key().isString()) {
        return absl::InvalidArgumentError(
            absl::StrCat("zip torch file: a key is a ", entry.key().tagKind(),
                         ", not a str"));
      }
      const std::string name = entry.key().toStringRef();
      if (!entry.value().isTensor() || !entry.value().toTensor().defined()) {
        return absl::InvalidArgumentError(
            absl::StrCat("zip torch file: entry '", name, "' is a ",
                         entry.value().tagKind(), ", not a tensor"));
      }
      out.emplace_back(name, entry.value()
                                 .toTensor()
                                 .detach()
                                 .to(torch::kCPU)
                                 .clone(at::MemoryFormat::Contiguous));
    }
    return out;
  });
}

}  // namespace

absl::StatusOr<StateDict> ParseTorchStateDict(absl::string_view bytes) {
  if (bytes.size() >= 4 &&
      bytes.substr(0, 4) == absl::string_view("PK\3\4", 4)) {
    return ParseZip(bytes);
  }
  if (bytes.size() >= 2 && bytes[0] == '\x80' && bytes[1] == '\x02') {
    LegacyParser parser(bytes);
    return parser.Parse();
  }
  return absl::InvalidArgumentError(
      "not a PyTorch file (neither a zip archive nor a protocol-2 pickle)");
}

absl::StatusOr<StateDict> ReadTorchStateDict(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  std::string bytes((std::istreambuf_iterator<char>(file)),
                    std::istreambuf_iterator<char>());
  if (file.bad())
    return absl::InternalError(absl::StrCat("cannot read ", path));
  absl::StatusOr<StateDict> result = ParseTorchStateDict(bytes);
  if (!result.ok()) {
    return absl::Status(result.status().code(),
                        absl::StrCat(path, ": ", result.status().message()));
  }
  return result;
}

}  // namespace mugl
