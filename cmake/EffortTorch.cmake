# Torch-heavy targets share one precompiled header: the LibTorch headers cost ~20 s per
# translation unit otherwise.
find_package(Torch REQUIRED)
function(effort_use_torch target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  target_precompile_headers(${target} PRIVATE <torch/torch.h>)
endfunction()
