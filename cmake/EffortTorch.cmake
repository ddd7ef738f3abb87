# Torch-heavy targets share one precompiled header: the LibTorch headers cost ~20 s per
# translation unit otherwise.
function(effort_use_torch target)
  find_package(Torch REQUIRED)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  target_precompile_headers(${target} PRIVATE <torch/torch.h>)
endfunction()
