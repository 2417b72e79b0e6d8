// libFuzzer entry point of plcr_fuzz_bvh (scripts/fuzz bvh); the body is
// plcr::fuzz::FuzzBvh in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzBvh(data, size);
  return 0;
}
