// libFuzzer entry point of plcr_fuzz_batch_json (scripts/fuzz batch_json); the body is
// plcr::fuzz::FuzzBatchJson in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzBatchJson(data, size);
  return 0;
}
