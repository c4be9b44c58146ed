// A named, ordered set of tensors: what a PyTorch state_dict holds, and what
// checkpoints store. Plain value type; not synchronised.
#ifndef MUGL_MODEL_STATE_DICT_H_
#define MUGL_MODEL_STATE_DICT_H_

#include <ATen/core/Tensor.h>

#include <string>
#include <utility>
#include <vector>

namespace mugl {

// Entries keep the order they were read or written in; names are unique.
// at::Tensor is torch::Tensor; this header includes only its declaration
// (ATen/core/Tensor.h, a tenth of torch/torch.h's compile time), so that the
// many files that include checkpoint.h without computing on tensors compile
// quickly. Code that calls tensor operations includes what it uses.
using StateDict = std::vector<std::pair<std::string, at::Tensor>>;

}  // namespace mugl

#endif  // MUGL_MODEL_STATE_DICT_H_
