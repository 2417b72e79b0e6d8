// libFuzzer entry point of plcr_fuzz_keypoints_csv (scripts/fuzz keypoints_csv); the body is
// plcr::fuzz::FuzzKeypointsCsv in fuzz_targets.cc.
#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  plcr::fuzz::FuzzKeypointsCsv(data, size);
  return 0;
}
