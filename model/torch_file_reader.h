// Reads a PyTorch state dict saved by Python's torch.save, in either format:
// the legacy (pre-1.6) stream of pickles followed by raw storages, or the zip
// format (>= 1.6). Both are parsed here with the safe PickleReader, not with
// LibTorch's torch::pickle_load, which 1.13 cannot use on untrusted input
// (crafted zip files crash it) and which turns an OrderedDict into None. Any
// code may call these; they are thread-safe (no shared state), never throw.
#ifndef MUGL_MODEL_TORCH_FILE_READER_H_
#define MUGL_MODEL_TORCH_FILE_READER_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "model/state_dict.h"

namespace mugl {

// Parses the bytes of a torch.save file whose top-level object is a dict (or
// collections.OrderedDict) of str -> tensor. The format is detected from the
// first bytes: "PK\x03\x04" is the zip format, 0x80 0x02 (pickle protocol 2)
// the legacy format; anything else is InvalidArgument "not a PyTorch file".
//
// Every tensor comes back as a contiguous CPU tensor that owns its memory and
// does not require grad, with the dtype of its storage (Float, Double, Half,
// BFloat16, Long, Int, Short, Char and Byte storages; others are refused).
// Entries are in the file's order, which is the order the dict was built in
// when it was saved (dict and OrderedDict both keep insertion order); names
// are unique.
//
// Input is treated as hostile: every read is bounds-checked, resources are
// capped, tensor extents are checked against their storages, storages against
// the bytes present, and the output may not exceed 8 times the input, all
// before anything is allocated. Only the objects a state dict needs are
// understood: GLOBAL may name collections.OrderedDict,
// torch._utils._rebuild_tensor_v2 and the storage classes, nothing else.
// Zip archives must be stored (uncompressed, as torch.save writes them) and
// not need Zip64 (under 4 GiB). Errors are InvalidArgument (malformed or
// unsupported) or ResourceExhausted (a cap was hit), and say which format.
absl::StatusOr<StateDict> ParseTorchStateDict(absl::string_view bytes);

// Reads the file at `path` and parses it as ParseTorchStateDict does.
// NotFound if the file cannot be opened.
absl::StatusOr<StateDict> ReadTorchStateDict(const std::string& path);

}  // namespace mugl

#endif  // MUGL_MODEL_TORCH_FILE_READER_H_
