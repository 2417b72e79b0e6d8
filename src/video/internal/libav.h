// What VideoReader (video_reader.cc) and VideoWriter (video_writer.cc) share
// of libav: its error texts, and its log kept off stderr (the error lines
// counted and the last 64 kept, for the reader's warnings()).
#pragma once

#include <cstdint>
#include <string>

namespace plcr::libav_internal {

// av_strerror's text of a libav error code ("libav error N" when it has none).
std::string AvError(int code);
// The text of the first error line libav logged after line number `after`, or "".
std::string FirstLibavErrorAfter(int64_t after);
// The error lines libav has logged so far.
int64_t LibavErrorCount();
// Once per process: libav's log goes to the kept lines instead of stderr, at AV_LOG_ERROR.
void QuietLibavOnce();

}  // namespace plcr::libav_internal
