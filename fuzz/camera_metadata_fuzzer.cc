// libFuzzer entry point of plcr_fuzz_camera_metadata (scripts/fuzz camera_metadata);
// the body is plcr::fuzz::FuzzCameraMetadata in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzCameraMetadata(data, size);
  return 0;
}
