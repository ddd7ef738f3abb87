#pragma once
// Checkpoint files one can trust: a digest of each file recorded at save time and checked at load
// time (a truncated or corrupted file is named), and weights loaded only into a module of the same
// architecture (a missing, extra or differently shaped parameter is named). LibTorch's own
// Module::load would silently take a tensor of another shape.
#include <torch/torch.h>

#include <string>

#include "framework/core/file_io.h"

namespace effort {

/// Loads serialized module weights (`bytes` of a model.pt) into `module`, checking every
/// parameter's and buffer's name and shape first; `source` names the file in errors.
void load_module_checked(torch::nn::Module& module, const std::string& bytes, const std::string& source);

}  // namespace effort
