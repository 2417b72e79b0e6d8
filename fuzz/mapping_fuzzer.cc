// libFuzzer entry point of plcr_fuzz_mapping (scripts/fuzz mapping); the body is
// plcr::fuzz::FuzzMapping in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzMapping(data, size);
  return 0;
}
