#include "io/trc_writer.h"

#include "internal/spool.h"

#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace plcr {

namespace {

constexpr size_t kSpillBytes = size_t{16} << 10;
constexpr double kMillimetresPerCentimetre = 10;

std::string Header(const std::string& file_name, double rate, int64_t frames) {
  std::string h = fmt::format("PathFileType\t4\t(X/Y/Z)\t{}\n", file_name);
  h += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  h += fmt::format("{0:g}\t{0:g}\t{1}\t{2}\tmm\t{0:g}\t1\t{1}\n", rate, frames, kNumJoints);
  h += "Frame#\tTime";
  for (int l = 0; l < kNumJoints; ++l) h += fmt::format("\t{}\t\t", JointName(l));
  h += "\n\t";
  for (int l = 1; l <= kNumJoints; ++l) h += fmt::format("\tX{0}\tY{0}\tZ{0}", l);
  return h + "\n\n";
}

}  // namespace

bool TrcWriteOptions::Check(std::string* error) const {
  if (frame_rate > 0 && frame_rate <= 1000 && std::isfinite(frame_rate)) return true;
  if (error) *error = fmt::format("the TRC frame rate must be in (0, 1000] Hz, got {}", frame_rate);
  return false;
}

TrcStreamWriter::TrcStreamWriter(const std::string& path, const TrcWriteOptions& options)
    : path_(path), rows_path_(PartPath(path)), options_(options) {
  std::string why;
  if (!options_.Check(&why)) throw OptionError("trc", why);
  Spill("wb");  // made now (empty): a folder where it cannot be written fails at the start
}

TrcStreamWriter::~TrcStreamWriter() {
  if (!closed_) RemoveTemporaryFile(rows_path_);
}

void TrcStreamWriter::Add(int64_t index, const JointPositions& joints_cm) {
  PLCR_CHECK_MSG(!closed_, "TrcStreamWriter::Add after Close");
  if (index < frames_)  // backwards, or the same frame again
    throw std::invalid_argument(fmt::format("TrcStreamWriter::Add: frame index {} after {}", index, frames_ - 1));
  while (frames_ < index) AppendRow(frames_, nullptr);
  AppendRow(index, joints_cm.allFinite() ? &joints_cm : nullptr);
}

void TrcStreamWriter::AppendRow(int64_t index, const JointPositions* joints_cm) {
  rows_ += fmt::format("{}\t{:.6f}", index + 1, static_cast<double>(index) / options_.frame_rate);
  for (int l = 0; l < kNumJoints; ++l) {
    if (!joints_cm) {
      rows_ += "\t\t\t";
      continue;
    }
    const Eigen::Vector3d mm = joints_cm->col(l) * kMillimetresPerCentimetre;
    rows_ += fmt::format("\t{:.3f}\t{:.3f}\t{:.3f}", mm.x(), mm.y(), mm.z());
  }
  rows_ += "\n";
  frames_ = index + 1;
  if (rows_.size() >= kSpillBytes) Spill("ab");
}

void TrcStreamWriter::Spill(const char* mode) { AppendToSpool(path_, rows_path_, mode, &rows_); }

void TrcStreamWriter::Close() {
  PLCR_CHECK_MSG(!closed_, "TrcStreamWriter::Close twice");
  Spill("ab");
  AtomicFileWriter file(path_);
  file.Write(Header(std::filesystem::path(path_).filename().string(), options_.frame_rate, frames_));
  CopySpool(path_, rows_path_, &file);
  file.Commit();
  closed_ = true;
  RemoveTemporaryFile(rows_path_);
}

}  // namespace plcr
