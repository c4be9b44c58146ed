// A minimal pickle virtual machine that is safe on hostile input: it runs the
// subset of protocol 2 that legacy (pre-1.6) torch.save writes and refuses
// everything else. It never imports or calls anything: GLOBAL only names a
// caller-whitelisted (module, name) pair, REDUCE of such a global is recorded
// as an object for the caller to interpret (except collections.OrderedDict(),
// which makes an empty ordered dict), and BINPERSID records the persistent id.
// Used by model/torch_file_reader.cc; any code may use it to inspect pickles.
// A PickleReader is not thread-safe; the objects it returns live as long as it.
#ifndef MUGL_MODEL_PICKLE_READER_H_
#define MUGL_MODEL_PICKLE_READER_H_

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// One unpickled value. Objects are owned by the PickleReader's arena and refer
// to each other by pointer; cycles are possible and harmless.
struct PickleObject {
  enum class Kind {
    kNone,
    kBool,
    kInt,     // fits in int64_t
    kBigInt,  // LONG1 that does not fit in int64_t
    kStr,
    kTuple,
    kList,
    kDict,          // dict or collections.OrderedDict
    kGlobal,        // a whitelisted (module, name), not resolved
    kPersistentId,  // BINPERSID: items[0] is the persistent id
    kReduce,        // REDUCE of a global: items = {callable, args tuple}
  };

  Kind kind = Kind::kNone;
  bool bool_value = false;  // kBool
  int64_t int_value = 0;    // kInt
  // kStr: the text (valid UTF-8). kBigInt: little-endian two's complement
  // bytes exactly as in the pickle. kGlobal: the module.
  std::string str;
  std::string name;                  // kGlobal: the attribute name
  std::vector<PickleObject*> items;  // kTuple, kList, kPersistentId, kReduce
  // kDict: entries in insertion order; keys are str, int, bool or None and
  // unique (a repeated key replaces the value in place, as Python does).
  std::vector<std::pair<PickleObject*, PickleObject*>> entries;
  bool ordered = false;  // kDict: made by collections.OrderedDict()
  // kDict: the state given to BUILD (a dict or None), or nullptr if none.
  // torch.save uses it for an OrderedDict's `_metadata`; Python would set it
  // as instance attributes.
  PickleObject* build_state = nullptr;

  bool IsStr(absl::string_view s) const {
    return kind == Kind::kStr && str == s;
  }
  bool IsGlobal(absl::string_view module, absl::string_view attr) const {
    return kind == Kind::kGlobal && str == module && name == attr;
  }
};

// Human-readable kind, e.g. "tuple", for error messages.
const char* PickleKindName(PickleObject::Kind kind);

// The value stored under the string key `key` of a kDict, or nullptr if the
// object is not a dict or has no such key. Linear in the dict's size.
const PickleObject* FindPickleDictStr(const PickleObject& dict,
                                      absl::string_view key);

// Resource caps; exceeding one makes Load() fail with ResourceExhausted.
struct PickleLimits {
  size_t max_stack = size_t{1} << 20;         // values on the stack
  size_t max_marks = size_t{1} << 12;         // open MARKs (nesting depth)
  size_t max_memo = size_t{1} << 20;          // memo entries per pickle
  size_t max_string_bytes = size_t{1} << 24;  // one BINUNICODE
  size_t max_global_bytes = 256;              // one GLOBAL line
  size_t max_objects = size_t{1} << 20;       // arena size, over all loads
};

class PickleReader {
 public:
  // `allowed_globals` lists the (module, name) pairs GLOBAL may name, e.g.
  // {"collections", "OrderedDict"}; any other GLOBAL is refused.
  explicit PickleReader(
      std::vector<std::pair<std::string, std::string>> allowed_globals,
      PickleLimits limits = PickleLimits());

  PickleReader(const PickleReader&) = delete;
  PickleReader& operator=(const PickleReader&) = delete;

  // Runs one pickle starting at bytes[*pos] up to and including its STOP and
  // returns the result; *pos is advanced past the STOP. Each call starts with
  // an empty memo. Errors (InvalidArgument for malformed or unsupported input,
  // ResourceExhausted for exceeded limits) name the opcode and the offset in
  // `bytes`. The returned object stays valid for the reader's lifetime.
  absl::StatusOr<const PickleObject*> Load(absl::string_view bytes,
                                           size_t* pos);

 private:
  class Run;

  absl::flat_hash_set<std::string> allowed_globals_;  // "module\nname"
  PickleLimits limits_;
  std::deque<PickleObject> arena_;
};

}  // namespace mugl

#endif  // MUGL_MODEL_PICKLE_READER_H_
