// A named, ordered set of tensors: what a PyTorch state_dict holds, and what
// checkpoints store. Plain value type; not synchronised.
#ifndef MUGL_MODEL_STATE_DICT_H_
#define MUGL_MODEL_STATE_DICT_H_

#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

namespace mugl {

// Entries keep the order they were read or written in; names are unique.
using StateDict = std::vector<std::pair<std::string, torch::Tensor>>;

}  // namespace mugl

#endif  // MUGL_MODEL_STATE_DICT_H_
