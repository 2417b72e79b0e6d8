// libFuzzer entry point of plcr_fuzz_mediapipe (scripts/fuzz mediapipe); the body is
// plcr::fuzz::FuzzMediapipe in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzMediapipe(data, size);
  return 0;
}
