// libFuzzer entry point of plcr_fuzz_openpose (scripts/fuzz openpose); the body is
// plcr::fuzz::FuzzOpenPose in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzOpenPose(data, size);
  return 0;
}
