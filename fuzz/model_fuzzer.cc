// libFuzzer entry point of plcr_fuzz_model (scripts/fuzz model); the body is
// plcr::fuzz::FuzzModel in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzModel(data, size);
  return 0;
}
