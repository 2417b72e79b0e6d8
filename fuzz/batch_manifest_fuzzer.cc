// libFuzzer entry point of plcr_fuzz_batch_manifest (scripts/fuzz batch_manifest); the body is
// plcr::fuzz::FuzzBatchManifest in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzBatchManifest(data, size);
  return 0;
}
