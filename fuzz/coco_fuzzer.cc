// libFuzzer entry point of plcr_fuzz_coco (scripts/fuzz coco); the body is
// plcr::fuzz::FuzzCoco in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzCoco(data, size);
  return 0;
}
