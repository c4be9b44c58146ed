// Reads a PyTorch state dict saved by Python's torch.save, in either format:
// the legacy (pre-1.6) stream of pickles followed by raw storages, which this
// file parses itself with the safe PickleReader, or the zip format (>= 1.6),
// which it hands to LibTorch's torch::pickle_load. Any code may call these;
// they are thread-safe (no shared state) and never throw.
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
// does not require grad, with the dtype of its storage (legacy: Float, Double,
// Half, BFloat16, Long, Int, Short, Char, Byte storages; zip: whatever
// LibTorch reads). Entries are in the file's order: the order the dict was
// built in when saved (both dict and OrderedDict keep insertion order, and
// LibTorch's GenericDict does too); names are unique.
//
// Legacy input is treated as hostile: all reads are bounds-checked, resources
// capped, tensor extents checked against their storages and storage sizes
// against the bytes present before anything is allocated; errors are
// InvalidArgument (malformed or unsupported) or ResourceExhausted (caps).
// Zip input is parsed by LibTorch; its errors come back as Internal.
absl::StatusOr<StateDict> ParseTorchStateDict(absl::string_view bytes);

// Reads the file at `path` and parses it as ParseTorchStateDict does.
// NotFound if the file cannot be opened.
absl::StatusOr<StateDict> ReadTorchStateDict(const std::string& path);

}  // namespace mugl

#endif  // MUGL_MODEL_TORCH_FILE_READER_H_
