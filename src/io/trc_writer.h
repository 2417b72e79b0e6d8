// OpenSim's TRC marker file (the text format of motion-capture markers that
// OpenSim's Scale and Inverse Kinematics tools read), written as the frames
// arrive: plcr's 18 joints as 18 markers named as in the CSV (waist, spine,
// ..., l_ankle), in millimetres, y up. The standard header (5 lines and a
// blank one): PathFileType, then DataRate, CameraRate, NumFrames, NumMarkers,
// Units, OrigDataRate, OrigDataStartFrame, OrigNumFrames and their values,
// then the Frame#/Time/marker-name row and the X1 Y1 Z1 ... row. A frame
// without a pose (not reconstructed) has empty marker cells, as OpenSim reads
// a missing marker.
#pragma once

#include "skeleton/skeleton.h"

#include <cstdint>
#include <string>

namespace plcr {

struct TrcWriteOptions {
  double frame_rate = 25;  // Hz: DataRate, CameraRate, OrigDataRate; frame i is at time i / rate
  bool Check(std::string* error) const;
};

// Rows go to a temporary beside path (PartPath(path)) in pieces of about
// 16 KiB, so memory does not grow with the frames; Close() writes the header
// (which counts the frames) and the rows atomically (AtomicFileWriter) and
// removes the temporary. Destroyed without Close(), nothing is left.
class TrcStreamWriter {
 public:
  // Throws OptionError for bad options, OutputError naming path when its temporary cannot be made.
  TrcStreamWriter(const std::string& path, const TrcWriteOptions& options);
  ~TrcStreamWriter();
  TrcStreamWriter(const TrcStreamWriter&) = delete;
  TrcStreamWriter& operator=(const TrcStreamWriter&) = delete;

  // Frame `index` (from the track's first frame, 0), joints in centimetres
  // (written as mm); the indices skipped since the last one are frames
  // without markers, as is a frame with a non-finite joint. index below the
  // last one given, or the same again: std::invalid_argument.
  void Add(int64_t index, const JointPositions& joints_cm);
  int64_t frames() const { return frames_; }
  // The file, complete; throws OutputError naming the path.
  void Close();

 private:
  void AppendRow(int64_t index, const JointPositions* joints_cm);
  void Spill(const char* mode);

  std::string path_, rows_path_;
  TrcWriteOptions options_;
  std::string rows_;  // rows not yet in the temporary
  int64_t frames_ = 0;
  bool closed_ = false;
};

}  // namespace plcr
