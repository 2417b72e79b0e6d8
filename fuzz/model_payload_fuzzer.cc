// libFuzzer entry point of plcr_fuzz_model_payload (scripts/fuzz model_payload); the body is
// plcr::fuzz::FuzzModelPayload in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzModelPayload(data, size);
  return 0;
}
