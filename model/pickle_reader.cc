#include "model/pickle_reader.h"

#include <cstring>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace mugl {
namespace {

using Kind = PickleObject::Kind;

// Every opcode of pickle protocols 0-5, for error messages only.
const char* OpcodeName(unsigned char op) {
  switch (op) {
    case '(':
      return "MARK";
    case '.':
      return "STOP";
    case '0':
      return "POP";
    case '1':
      return "POP_MARK";
    case '2':
      return "DUP";
    case 'F':
      return "FLOAT";
    case 'I':
      return "INT";
    case 'J':
      return "BININT";
    case 'K':
      return "BININT1";
    case 'L':
      return "LONG";
    case 'M':
      return "BININT2";
    case 'N':
      return "NONE";
    case 'P':
      return "PERSID";
    case 'Q':
      return "BINPERSID";
    case 'R':
      return "REDUCE";
    case 'S':
      return "STRING";
    case 'T':
      return "BINSTRING";
    case 'U':
      return "SHORT_BINSTRING";
    case 'V':
      return "UNICODE";
    case 'X':
      return "BINUNICODE";
    case 'a':
      return "APPEND";
    case 'b':
      return "BUILD";
    case 'c':
      return "GLOBAL";
    case 'd':
      return "DICT";
    case '}':
      return "EMPTY_DICT";
    case 'e':
      return "APPENDS";
    case 'g':
      return "GET";
    case 'h':
      return "BINGET";
    case 'i':
      return "INST";
    case 'j':
      return "LONG_BINGET";
    case 'l':
      return "LIST";
    case ']':
      return "EMPTY_LIST";
    case 'o':
      return "OBJ";
    case 'p':
      return "PUT";
    case 'q':
      return "BINPUT";
    case 'r':
      return "LONG_BINPUT";
    case 's':
      return "SETITEM";
    case 't':
      return "TUPLE";
    case ')':
      return "EMPTY_TUPLE";
    case 'u':
      return "SETITEMS";
    case 'G':
      return "BINFLOAT";
    case 'B':
      return "BINBYTES";
    case 'C':
      return "SHORT_BINBYTES";
    case 0x80:
      return "PROTO";
    case 0x81:
      return "NEWOBJ";
    case 0x82:
      return "EXT1";
    case 0x83:
      return "EXT2";
    case 0x84:
      return "EXT4";
    case 0x85:
      return "TUPLE1";
    case 0x86:
      return "TUPLE2";
    case 0x87:
      return "TUPLE3";
    case 0x88:
      return "NEWTRUE";
    case 0x89:
      return "NEWFALSE";
    case 0x8a:
      return "LONG1";
    case 0x8b:
      return "LONG4";
    case 0x8c:
      return "SHORT_BINUNICODE";
    case 0x8d:
      return "BINUNICODE8";
    case 0x8e:
      return "BINBYTES8";
    case 0x8f:
      return "EMPTY_SET";
    case 0x90:
      return "ADDITEMS";
    case 0x91:
      return "FROZENSET";
    case 0x92:
      return "NEWOBJ_EX";
    case 0x93:
      return "STACK_GLOBAL";
    case 0x94:
      return "MEMOIZE";
    case 0x95:
      return "FRAME";
    case 0x96:
      return "BYTEARRAY8";
    case 0x97:
      return "NEXT_BUFFER";
    case 0x98:
      return "READONLY_BUFFER";
    default:
      return nullptr;
  }
}

std::string DescribeOpcode(unsigned char op) {
  const char* name = OpcodeName(op);
  if (name == nullptr) return absl::StrFormat("unknown opcode 0x%02x", op);
  if (op >= 0x20 && op < 0x7f) {
    return absl::StrFormat("%s ('%c', 0x%02x)", name, op, op);
  }
  return absl::StrFormat("%s (0x%02x)", name, op);
}

// Strict UTF-8 check: no overlong forms, no surrogates, nothing above
// U+10FFFF.
bool IsValidUtf8(absl::string_view s) {
  size_t i = 0;
  const size_t n = s.size();
  while (i < n) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t len;
    uint32_t cp;
    if ((c & 0xe0) == 0xc0) {
      len = 2;
      cp = c & 0x1f;
    } else if ((c & 0xf0) == 0xe0) {
      len = 3;
      cp = c & 0x0f;
    } else if ((c & 0xf8) == 0xf0) {
      len = 4;
      cp = c & 0x07;
    } else {
      return false;
    }
    if (n - i < len) return false;
    for (size_t k = 1; k < len; ++k) {
      const unsigned char cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3f);
    }
    static constexpr uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
      return false;
    }
    i += len;
  }
  return true;
}

std::string GlobalKey(absl::string_view module, absl::string_view name) {
  return absl::StrCat(module, "\n", name);
}

}  // namespace

const char* PickleKindName(PickleObject::Kind kind) {
  switch (kind) {
    case Kind::kNone:
      return "None";
    case Kind::kBool:
      return "bool";
    case Kind::kInt:
      return "int";
    case Kind::kBigInt:
      return "big int";
    case Kind::kStr:
      return "str";
    case Kind::kTuple:
      return "tuple";
    case Kind::kList:
      return "list";
    case Kind::kDict:
      return "dict";
    case Kind::kGlobal:
      return "global";
    case Kind::kPersistentId:
      return "persistent id";
    case Kind::kReduce:
      return "reduce";
  }
  return "?";
}

const PickleObject* FindPickleDictStr(const PickleObject& dict,
                                      absl::string_view key) {
  if (dict.kind != Kind::kDict) return nullptr;
  for (const auto& [k, v] : dict.entries) {
    if (k->IsStr(key)) return v;
  }
  return nullptr;
}

PickleReader::PickleReader(
    std::vector<std::pair<std::string, std::string>> allowed_globals,
    PickleLimits limits)
    : limits_(limits) {
  for (const auto& [module, name] : allowed_globals) {
    allowed_globals_.insert(GlobalKey(module, name));
  }
}

// The state of one Load(): stack, marks, memo and the dict key indexes.
class PickleReader::Run {
 public:
  Run(PickleReader& reader, absl::string_view bytes, size_t pos)
      : reader_(reader), limits_(reader.limits_), bytes_(bytes), pos_(pos) {}

  absl::StatusOr<const PickleObject*> Execute(size_t* end_pos);

 private:
  // Error helpers: all name the current opcode and its offset.
  absl::Status Invalid(absl::string_view what) const {
    return absl::InvalidArgumentError(absl::StrCat(
        "pickle: ", DescribeOpcode(op_), " at offset ", op_pos_, ": ", what));
  }
  absl::Status Exhausted(absl::string_view what) const {
    return absl::ResourceExhaustedError(absl::StrCat(
        "pickle: ", DescribeOpcode(op_), " at offset ", op_pos_, ": ", what));
  }

  absl::Status Need(size_t n) const {
    if (bytes_.size() - pos_ < n) {
      return Invalid(absl::StrCat("truncated: needs ", n, " more bytes, ",
                                  bytes_.size() - pos_, " left"));
    }
    return absl::OkStatus();
  }
  // Little-endian unsigned integer of `n` <= 8 bytes; caller checked Need(n).
  uint64_t ReadLe(size_t n) {
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) {
      v |= uint64_t{static_cast<unsigned char>(bytes_[pos_ + i])} << (8 * i);
    }
    pos_ += n;
    return v;
  }

  absl::StatusOr<PickleObject*> New(Kind kind) {
    if (reader_.arena_.size() >= limits_.max_objects) {
      return Exhausted(
          absl::StrCat("more than ", limits_.max_objects, " objects"));
    }
    PickleObject& obj = reader_.arena_.emplace_back();
    obj.kind = kind;
    return &obj;
  }

  size_t Fence() const { return marks_.empty() ? 0 : marks_.back(); }

  absl::Status Push(PickleObject* obj) {
    if (stack_.size() >= limits_.max_stack) {
      return Exhausted(
          absl::StrCat("stack deeper than ", limits_.max_stack, " values"));
    }
    stack_.push_back(obj);
    return absl::OkStatus();
  }
  absl::StatusOr<PickleObject*> Pop() {
    if (stack_.size() <= Fence()) return Invalid("stack underflow");
    PickleObject* obj = stack_.back();
    stack_.pop_back();
    return obj;
  }
  absl::StatusOr<PickleObject*> Top() const {
    if (stack_.size() <= Fence()) return Invalid("stack underflow");
    return stack_.back();
  }
  // Pops the innermost MARK; returns the stack index it marked.
  absl::StatusOr<size_t> PopMark() {
    if (marks_.empty()) return Invalid("no MARK to close");
    const size_t mark = marks_.back();
    marks_.pop_back();
    return mark;
  }

  absl::Status DoMemoPut(uint32_t key);
  absl::Status DoMemoGet(uint32_t key);
  absl::Status DoTuple(size_t n);
  absl::Status DoGlobal();
  absl::Status DoReduce();
  absl::Status DoBuild();
  absl::Status DoSetItems(size_t first, size_t end);
  absl::Status DoLong1();
  absl::Status DoBinUnicode();

  PickleReader& reader_;
  const PickleLimits& limits_;
  absl::string_view bytes_;
  size_t pos_;
  size_t op_pos_ = 0;
  unsigned char op_ = 0;
  std::vector<PickleObject*> stack_;
  std::vector<size_t> marks_;
  absl::flat_hash_map<uint32_t, PickleObject*> memo_;
  // Per-dict key indexes, so that SETITEM is O(1). Keys of str objects point
  // into the (immutable) key object's text, so they are never copied.
  struct DictIndex {
    absl::flat_hash_map<absl::string_view, size_t> str_keys;
    absl::flat_hash_map<int64_t, size_t> int_keys;
    size_t none_key = std::numeric_limits<size_t>::max();
  };
  absl::flat_hash_map<const PickleObject*, DictIndex> dict_index_;
};

absl::Status PickleReader::Run::DoMemoPut(uint32_t key) {
  absl::StatusOr<PickleObject*> top = Top();
  if (!top.ok()) return top.status();
  if (memo_.size() >= limits_.max_memo && !memo_.contains(key)) {
    return Exhausted(
        absl::StrCat("memo larger than ", limits_.max_memo, " entries"));
  }
  memo_[key] = *top;
  return absl::OkStatus();
}

absl::Status PickleReader::Run::DoMemoGet(uint32_t key) {
  auto it = memo_.find(key);
  if (it == memo_.end()) {
    return Invalid(absl::StrCat("memo key ", key, " was never stored"));
  }
  return Push(it->second);
}

absl::Status PickleReader::Run::DoTuple(size_t n) {
  if (stack_.size() - Fence() < n) return Invalid("stack underflow");
  absl::StatusOr<PickleObject*> tuple = New(Kind::kTuple);
  if (!tuple.ok()) return tuple.status();
  (*tuple)->items.assign(stack_.end() - n, stack_.end());
  stack_.resize(stack_.size() - n);
  return Push(*tuple);
}

absl::Status PickleReader::Run::DoGlobal() {
  std::string parts[2];
  for (std::string& part : parts) {
    const size_t limit =
        std::min(bytes_.size() - pos_, limits_.max_global_bytes + 1);
    const size_t nl = bytes_.substr(pos_, limit).find('\n');
    if (nl == absl::string_view::npos) {
      return limit > limits_.max_global_bytes
                 ? Invalid(absl::StrCat("name longer than ",
                                        limits_.max_global_bytes, " bytes"))
                 : Invalid("truncated: name has no newline");
    }
    part = std::string(bytes_.substr(pos_, nl));
    pos_ += nl + 1;
  }
  if (!reader_.allowed_globals_.contains(GlobalKey(parts[0], parts[1]))) {
    std::string shown = absl::StrCat(parts[0], ".", parts[1]);
    if (!IsValidUtf8(shown)) shown = "(not UTF-8)";
    return Invalid(absl::StrCat("global '", shown, "' is not allowed"));
  }
  absl::StatusOr<PickleObject*> global = New(Kind::kGlobal);
  if (!global.ok()) return global.status();
  (*global)->str = std::move(parts[0]);
  (*global)->name = std::move(parts[1]);
  return Push(*global);
}

absl::Status PickleReader::Run::DoReduce() {
  absl::StatusOr<PickleObject*> args = Pop();
  if (!args.ok()) return args.status();
  absl::StatusOr<PickleObject*> callable = Pop();
  if (!callable.ok()) return callable.status();
  if ((*callable)->kind != Kind::kGlobal) {
    return Invalid(absl::StrCat(
        "callable is a ", PickleKindName((*callable)->kind), ", not a global"));
  }
  if ((*args)->kind != Kind::kTuple) {
    return Invalid(absl::StrCat(
        "arguments are a ", PickleKindName((*args)->kind), ", not a tuple"));
  }
  if ((*callable)->IsGlobal("collections", "OrderedDict")) {
    if (!(*args)->items.empty()) {
      return Invalid("collections.OrderedDict with arguments is unsupported");
    }
    absl::StatusOr<PickleObject*> dict = New(Kind::kDict);
    if (!dict.ok()) return dict.status();
    (*dict)->ordered = true;
    return Push(*dict);
  }
  absl::StatusOr<PickleObject*> reduce = New(Kind::kReduce);
  if (!reduce.ok()) return reduce.status();
  (*reduce)->items = {*callable, *args};
  return Push(*reduce);
}

absl::Status PickleReader::Run::DoBuild() {
  absl::StatusOr<PickleObject*> state = Pop();
  if (!state.ok()) return state.status();
  absl::StatusOr<PickleObject*> target = Top();
  if (!target.ok()) return target.status();
  if ((*target)->kind != Kind::kDict) {
    return Invalid(absl::StrCat("target is a ", PickleKindName((*target)->kind),
                                "; only a dict's state can be set"));
  }
  if ((*state)->kind != Kind::kDict && (*state)->kind != Kind::kNone) {
    return Invalid(absl::StrCat("state is a ", PickleKindName((*state)->kind),
                                ", not a dict or None"));
  }
  (*target)->build_state = *state;
  return absl::OkStatus();
}

// Sets stack_[first, end) as key, value pairs into the dict at stack_[first-1]
// and removes them from the stack. The caller has popped any MARK.
absl::Status PickleReader::Run::DoSetItems(size_t first, size_t end) {
  if ((end - first) % 2 != 0) return Invalid("odd number of keys and values");
  if (first == 0 || first - 1 < Fence()) return Invalid("stack underflow");
  PickleObject* dict = stack_[first - 1];
  if (dict->kind != Kind::kDict) {
    return Invalid(absl::StrCat("target is a ", PickleKindName(dict->kind),
                                ", not a dict"));
  }
  DictIndex& index = dict_index_[dict];
  for (size_t i = first; i < end; i += 2) {
    PickleObject* key = stack_[i];
    PickleObject* value = stack_[i + 1];
    size_t* slot = nullptr;
    size_t dummy = std::numeric_limits<size_t>::max();
    switch (key->kind) {
      case Kind::kStr: {
        auto [it, inserted] =
            index.str_keys.try_emplace(absl::string_view(key->str), dummy);
        slot = &it->second;
        break;
      }
      case Kind::kInt:
      case Kind::kBool: {
        // True == 1 and False == 0 as dict keys, as in Python.
        const int64_t k =
            key->kind == Kind::kInt ? key->int_value : key->bool_value;
        auto [it, inserted] = index.int_keys.try_emplace(k, dummy);
        slot = &it->second;
        break;
      }
      case Kind::kNone:
        slot = &index.none_key;
        break;
      default:
        return Invalid(absl::StrCat("unsupported dict key type ",
                                    PickleKindName(key->kind)));
    }
    if (*slot == std::numeric_limits<size_t>::max()) {
      *slot = dict->entries.size();
      dict->entries.emplace_back(key, value);
    } else {
      dict->entries[*slot].second = value;
    }
  }
  stack_.resize(first);
  return absl::OkStatus();
}

absl::Status PickleReader::Run::DoLong1() {
  if (absl::Status s = Need(1); !s.ok()) return s;
  const size_t n = static_cast<unsigned char>(bytes_[pos_]);
  ++pos_;
  if (absl::Status s = Need(n); !s.ok()) return s;
  absl::string_view raw = bytes_.substr(pos_, n);
  pos_ += n;
  // Fits in int64 if every byte past the 8th repeats the sign of byte 8.
  bool fits = true;
  if (n > 8) {
    const bool negative = (static_cast<unsigned char>(raw[7]) & 0x80) != 0;
    const char fill = negative ? '\xff' : '\0';
    for (size_t i = 8; i < n; ++i) fits = fits && raw[i] == fill;
  }
  absl::StatusOr<PickleObject*> obj = New(fits ? Kind::kInt : Kind::kBigInt);
  if (!obj.ok()) return obj.status();
  if (fits) {
    uint64_t v = 0;
    const size_t m = std::min<size_t>(n, 8);
    for (size_t i = 0; i < m; ++i) {
      v |= uint64_t{static_cast<unsigned char>(raw[i])} << (8 * i);
    }
    if (m > 0 && m < 8 && (static_cast<unsigned char>(raw[m - 1]) & 0x80)) {
      v |= ~uint64_t{0} << (8 * m);  // sign-extend
    }
    int64_t signed_value;
    std::memcpy(&signed_value, &v, sizeof(v));
    (*obj)->int_value = signed_value;
  } else {
    (*obj)->str = std::string(raw);
  }
  return Push(*obj);
}

absl::Status PickleReader::Run::DoBinUnicode() {
  if (absl::Status s = Need(4); !s.ok()) return s;
  const uint64_t len = ReadLe(4);
  if (len > limits_.max_string_bytes) {
    return Exhausted(absl::StrCat("string of ", len, " bytes is longer than ",
                                  limits_.max_string_bytes));
  }
  if (absl::Status s = Need(len); !s.ok()) return s;
  absl::string_view text = bytes_.substr(pos_, len);
  pos_ += len;
  if (!IsValidUtf8(text)) return Invalid("string is not valid UTF-8");
  absl::StatusOr<PickleObject*> obj = New(Kind::kStr);
  if (!obj.ok()) return obj.status();
  (*obj)->str = std::string(text);
  return Push(*obj);
}

absl::StatusOr<const PickleObject*> PickleReader::Run::Execute(
    size_t* end_pos) {
  if (pos_ > bytes_.size()) {
    return absl::InvalidArgumentError("pickle: start offset past the end");
  }
  while (true) {
    op_pos_ = pos_;
    if (pos_ >= bytes_.size()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "pickle: truncated at offset ", pos_, ": no STOP opcode"));
    }
    op_ = static_cast<unsigned char>(bytes_[pos_]);
    ++pos_;
    absl::Status status;
    switch (op_) {
      case 0x80: {  // PROTO
        if (status = Need(1); !status.ok()) break;
        const unsigned proto = static_cast<unsigned char>(bytes_[pos_++]);
        if (proto != 2) {
          status = Invalid(
              absl::StrCat("protocol ", proto, " is unsupported (only 2 is)"));
        }
        break;
      }
      case '.': {  // STOP
        if (!marks_.empty()) return Invalid("unclosed MARK");
        if (stack_.size() != 1) {
          return Invalid(absl::StrCat("stack holds ", stack_.size(),
                                      " values, expected exactly 1"));
        }
        *end_pos = pos_;
        return stack_.back();
      }
      case '(':  // MARK
        if (marks_.size() >= limits_.max_marks) {
          status = Exhausted(
              absl::StrCat("MARKs nested deeper than ", limits_.max_marks));
        } else {
          marks_.push_back(stack_.size());
        }
        break;
      case 'c':  // GLOBAL
        status = DoGlobal();
        break;
      case 'Q': {  // BINPERSID
        absl::StatusOr<PickleObject*> pid = Pop();
        if (!pid.ok()) return pid.status();
        absl::StatusOr<PickleObject*> obj = New(Kind::kPersistentId);
        if (!obj.ok()) return obj.status();
        (*obj)->items = {*pid};
        status = Push(*obj);
        break;
      }
      case 'R':  // REDUCE
        status = DoReduce();
        break;
      case 'b':  // BUILD
        status = DoBuild();
        break;
      case 't': {  // TUPLE
        absl::StatusOr<size_t> mark = PopMark();
        if (!mark.ok()) return mark.status();
        status = DoTuple(stack_.size() - *mark);
        break;
      }
      case ')':  // EMPTY_TUPLE
        status = DoTuple(0);
        break;
      case 0x85:  // TUPLE1
        status = DoTuple(1);
        break;
      case 0x86:  // TUPLE2
        status = DoTuple(2);
        break;
      case 0x87:  // TUPLE3
        status = DoTuple(3);
        break;
      case '}':    // EMPTY_DICT
      case ']': {  // EMPTY_LIST
        absl::StatusOr<PickleObject*> obj =
            New(op_ == '}' ? Kind::kDict : Kind::kList);
        if (!obj.ok()) return obj.status();
        status = Push(*obj);
        break;
      }
      case 's':  // SETITEM
        if (stack_.size() - Fence() < 3) {
          status = Invalid("stack underflow");
        } else {
          status = DoSetItems(stack_.size() - 2, stack_.size());
        }
        break;
      case 'u': {  // SETITEMS
        absl::StatusOr<size_t> mark = PopMark();
        if (!mark.ok()) return mark.status();
        status = DoSetItems(*mark, stack_.size());
        break;
      }
      case 'e': {  // APPENDS
        absl::StatusOr<size_t> mark = PopMark();
        if (!mark.ok()) return mark.status();
        if (*mark == 0 || *mark - 1 < Fence()) {
          status = Invalid("stack underflow");
          break;
        }
        PickleObject* list = stack_[*mark - 1];
        if (list->kind != Kind::kList) {
          status = Invalid(absl::StrCat(
              "target is a ", PickleKindName(list->kind), ", not a list"));
          break;
        }
        list->items.insert(list->items.end(), stack_.begin() + *mark,
                           stack_.end());
        stack_.resize(*mark);
        break;
      }
      case 'q':  // BINPUT
      case 'h':  // BINGET
        if (status = Need(1); !status.ok()) break;
        status = op_ == 'q' ? DoMemoPut(ReadLe(1)) : DoMemoGet(ReadLe(1));
        break;
      case 'r':  // LONG_BINPUT
      case 'j':  // LONG_BINGET
        if (status = Need(4); !status.ok()) break;
        status = op_ == 'r' ? DoMemoPut(ReadLe(4)) : DoMemoGet(ReadLe(4));
        break;
      case 'J':    // BININT
      case 'K':    // BININT1
      case 'M': {  // BININT2
        const size_t n = op_ == 'J' ? 4 : op_ == 'K' ? 1 : 2;
        if (status = Need(n); !status.ok()) break;
        const uint64_t raw = ReadLe(n);
        absl::StatusOr<PickleObject*> obj = New(Kind::kInt);
        if (!obj.ok()) return obj.status();
        (*obj)->int_value =
            op_ == 'J'
                ? int64_t{static_cast<int32_t>(static_cast<uint32_t>(raw))}
                : static_cast<int64_t>(raw);
        status = Push(*obj);
        break;
      }
      case 0x8a:  // LONG1
        status = DoLong1();
        break;
      case 'X':  // BINUNICODE
        status = DoBinUnicode();
        break;
      case 'N':     // NONE
      case 0x88:    // NEWTRUE
      case 0x89: {  // NEWFALSE
        absl::StatusOr<PickleObject*> obj =
            New(op_ == 'N' ? Kind::kNone : Kind::kBool);
        if (!obj.ok()) return obj.status();
        (*obj)->bool_value = op_ == 0x88;
        status = Push(*obj);
        break;
      }
      default:
        status = Invalid("opcode is not supported by this reader");
        break;
    }
    if (!status.ok()) return status;
  }
}

absl::StatusOr<const PickleObject*> PickleReader::Load(absl::string_view bytes,
                                                       size_t* pos) {
  Run run(*this, bytes, *pos);
  return run.Execute(pos);
}

}  // namespace mugl
