// libFuzzer entry point of plcr_fuzz_yolo (scripts/fuzz yolo); the body is
// plcr::fuzz::FuzzYolo in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzYolo(data, size);
  return 0;
}
