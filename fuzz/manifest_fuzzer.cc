// libFuzzer entry point of plcr_fuzz_manifest (scripts/fuzz manifest); the body is
// plcr::fuzz::FuzzManifest in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzManifest(data, size);
  return 0;
}
