# Torch-heavy targets share one precompiled header, built once by effort_torch and reused by every
# other target (the LibTorch headers cost ~20 s per translation unit, and ~1 min per header built).
# Reuse needs the same compile options everywhere: all targets take them from effort_build_options,
# and -Winvalid-pch reports a target that could not use it.
find_package(Torch REQUIRED)
function(effort_use_torch target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  if(target STREQUAL "effort_torch")
    target_precompile_headers(${target} PRIVATE <torch/torch.h>)
  else()
    target_precompile_headers(${target} REUSE_FROM effort_torch)
  endif()
endfunction()
