// libFuzzer entry point of plcr_fuzz_mmpose (scripts/fuzz mmpose); the body is
// plcr::fuzz::FuzzMmpose in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzMmpose(data, size);
  return 0;
}
