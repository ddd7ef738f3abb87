// The translation unit that builds the shared LibTorch precompiled header (EffortTorch.cmake).
