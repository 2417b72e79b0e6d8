// Tests of VideoReader / VideoWriter: round trips through libx264 + MP4 with a
// synthetic moving pattern, the frame rate as a rational, odd sizes, faststart,
// the .part file, and the errors (missing, not a video, a directory, a
// truncated file, an unwritable folder). No ffmpeg/ffprobe CLI is used.
#include "video/video_io.h"

#include "util/error.h"
#include "util/file.h"
#include "util/timer.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <array>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "../common/test_util.h"

namespace plcr {
namespace {

namespace fs = std::filesystem;

// A smooth moving pattern (gradients drifting with t) plus a bright square
// crossing the frame: compressible, but every frame differs.
Image Pattern(int width, int height, int t) {
  Image image(width, height);
  const int square_x = (10 + 5 * t) % std::max(1, width - 40);
  const int square_y = (20 + 3 * t) % std::max(1, height - 40);
  for (int y = 0; y < height; ++y) {
    uint8_t* row = image.row(y);
    for (int x = 0; x < width; ++x) {
      double b = 128 + 90 * std::sin((x + 4.0 * t) / 23.0);
      double g = 128 + 90 * std::cos((y + 3.0 * t) / 29.0);
      double r = 40 + 0.5 * ((x + y + 2 * t) % 360);
      if (x >= square_x && x < square_x + 40 && y >= square_y && y < square_y + 40) b = g = r = 235;
      row[3 * x + 0] = static_cast<uint8_t>(std::lround(b));
      row[3 * x + 1] = static_cast<uint8_t>(std::lround(g));
      row[3 * x + 2] = static_cast<uint8_t>(std::lround(r));
    }
  }
  return image;
}

// Mean absolute difference per channel over the top-left width x height of both.
double MeanAbsDiff(const Image& a, const Image& b, int width, int height) {
  double sum = 0;
  for (int y = 0; y < height; ++y) {
    const uint8_t* ra = a.row(y);
    const uint8_t* rb = b.row(y);
    for (int k = 0; k < 3 * width; ++k) sum += std::abs(static_cast<int>(ra[k]) - static_cast<int>(rb[k]));
  }
  return sum / (3.0 * width * height);
}

// Mean absolute difference per channel between column xa of a and column xb
// of b (over the rows both have).
double ColumnDiff(const Image& a, int xa, const Image& b, int xb) {
  const int rows = std::min(a.height, b.height);
  double sum = 0;
  for (int y = 0; y < rows; ++y)
    for (int k = 0; k < 3; ++k) sum += std::abs(int(a.row(y)[3 * xa + k]) - int(b.row(y)[3 * xb + k]));
  return sum / (3.0 * rows);
}
double RowDiff(const Image& a, int ya, const Image& b, int yb) {
  const int cols = std::min(a.width, b.width);
  double sum = 0;
  for (int x = 0; x < 3 * cols; ++x) sum += std::abs(int(a.row(ya)[x]) - int(b.row(yb)[x]));
  return sum / (3.0 * cols);
}

void WritePatternVideo(const std::string& path, int width, int height, double fps, int frames, int crf = 18) {
  EncoderOptions options;
  options.crf = crf;
  auto writer = VideoWriter::Open(path, width, height, fps, options);
  for (int t = 0; t < frames; ++t) writer->Write(Pattern(width, height, t));
  EXPECT_EQ(writer->frames_written(), frames);
  writer->Close();
}

// Top-level MP4 box types in file order.
std::vector<std::string> TopLevelBoxes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> boxes;
  size_t pos = 0;
  auto be32 = [&](size_t p) {
    return (uint64_t(uint8_t(bytes[p])) << 24) | (uint64_t(uint8_t(bytes[p + 1])) << 16) |
           (uint64_t(uint8_t(bytes[p + 2])) << 8) | uint64_t(uint8_t(bytes[p + 3]));
  };
  while (pos + 8 <= bytes.size()) {
    uint64_t size = be32(pos);
    boxes.push_back(bytes.substr(pos + 4, 4));
    if (size == 1) {
      if (pos + 16 > bytes.size()) break;
      size = (be32(pos + 8) << 32) | be32(pos + 12);
    } else if (size == 0) {
      size = bytes.size() - pos;
    }
    if (size < 8) break;
    pos += size;
  }
  return boxes;
}

int IndexOf(const std::vector<std::string>& v, const std::string& s) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i] == s) return static_cast<int>(i);
  return -1;
}

template <typename F>
std::string InputErrorMessage(F&& f) {
  try {
    f();
  } catch (const OutputError& e) {
    return std::string("OutputError: ") + e.what();
  } catch (const InputError& e) {
    return std::string("InputError: ") + e.what();
  }
  return "no error";
}

TEST(VideoIo, RoundTrip25fps) {
  test::TempDir dir;
  const std::string path = dir / "pattern.mp4";
  WritePatternVideo(path, 320, 240, 25.0, 50);
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(PartPath(path)));

  const std::vector<std::string> boxes = TopLevelBoxes(path);
  const int moov = IndexOf(boxes, "moov"), mdat = IndexOf(boxes, "mdat");
  ASSERT_GE(moov, 0);
  ASSERT_GE(mdat, 0);
  EXPECT_LT(moov, mdat) << "faststart: moov must come before mdat";

  auto reader = VideoReader::Open(path);
  const VideoInfo& info = reader->info();
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 240);
  EXPECT_NEAR(info.fps, 25.0, 1e-9);
  EXPECT_EQ(info.frame_count, 50);
  EXPECT_NEAR(info.duration_seconds, 2.0, 1e-6);
  EXPECT_EQ(info.codec, "h264");

  Image frame;
  double worst = 0;
  int n = 0;
  while (reader->Read(&frame)) {
    ASSERT_EQ(frame.width, 320);
    ASSERT_EQ(frame.height, 240);
    ASSERT_EQ(frame.bgr.size(), 320u * 240u * 3u);
    worst = std::max(worst, MeanAbsDiff(frame, Pattern(320, 240, n), 320, 240));
    ++n;
  }
  EXPECT_EQ(n, 50);
  EXPECT_EQ(reader->frames_read(), 50);
  EXPECT_FALSE(reader->truncated());
  EXPECT_LT(worst, 6.0) << "mean abs difference per channel, worst frame";
  std::cout << "[ info ] CRF 18 round trip: worst frame mean abs difference " << worst << " per channel\n";
  EXPECT_FALSE(reader->Read(&frame)) << "Read after the end stays false";
}

// One encoder thread and one decoder thread (plcr video --threads 1): the
// same round trip.
TEST(VideoIo, RoundTripWithOneCodecThread) {
  test::TempDir dir;
  const std::string path = dir / "one_thread.mp4";
  EncoderOptions options;
  options.crf = 18;
  options.threads = 1;
  auto writer = VideoWriter::Open(path, 320, 240, 25.0, options);
  for (int t = 0; t < 20; ++t) writer->Write(Pattern(320, 240, t));
  writer->Close();
  auto reader = VideoReader::Open(path, 1);
  Image frame;
  double worst = 0;
  int n = 0;
  while (reader->Read(&frame)) worst = std::max(worst, MeanAbsDiff(frame, Pattern(320, 240, n++), 320, 240));
  EXPECT_EQ(n, 20);
  EXPECT_LT(worst, 6.0) << "mean abs difference per channel, worst frame";
  std::string why;
  options.threads = -1;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_NE(why.find("threads"), std::string::npos) << why;
}

// Widths that are not a multiple of 8 or 16 (swscale's SIMD rows): every column comes back.
TEST(VideoIo, RoundTripWidthsNotMultipleOf16) {
  test::TempDir dir;
  for (const int width : {202, 328, 100, 66}) {
    const std::string path = dir / ("w" + std::to_string(width) + ".mp4");
    WritePatternVideo(path, width, 90, 25.0, 5);
    auto reader = VideoReader::Open(path);
    Image frame;
    int n = 0;
    while (reader->Read(&frame)) {
      ASSERT_EQ(frame.width, width);
      ASSERT_EQ(frame.height, 90);
      const Image expected = Pattern(width, 90, n);
      EXPECT_LT(MeanAbsDiff(frame, expected, width, 90), 6.0) << width;
      for (int x = width - 9; x < width; ++x)
        EXPECT_LT(ColumnDiff(frame, x, expected, x), 10.0) << width << " column " << x;
      ++n;
    }
    EXPECT_EQ(n, 5) << width;
  }
}

TEST(VideoIo, NtscFrameRateReadsBack) {
  test::TempDir dir;
  const std::string path = dir / "ntsc.mp4";
  {
    auto writer = VideoWriter::Open(path, 160, 120, 29.97);
    EXPECT_EQ(writer->fps_numerator(), 30000);
    EXPECT_EQ(writer->fps_denominator(), 1001);
    for (int t = 0; t < 30; ++t) writer->Write(Pattern(160, 120, t));
    writer->Close();
  }
  auto reader = VideoReader::Open(path);
  EXPECT_NEAR(reader->info().fps, 30000.0 / 1001.0, 1e-6);
  EXPECT_NEAR(reader->info().fps, 29.97, 1e-3);
  EXPECT_EQ(reader->info().frame_count, 30);
  EXPECT_NEAR(reader->info().duration_seconds, 30 * 1001.0 / 30000.0, 1e-4);
  Image frame;
  while (reader->Read(&frame)) {
  }
  EXPECT_EQ(reader->frames_read(), 30);
}

TEST(VideoIo, FrameRateRationals) {
  test::TempDir dir;
  struct Case {
    double fps;
    int num, den;
  };
  for (const Case& c :
       {Case{25, 25, 1}, Case{30, 30, 1}, Case{23.976, 24000, 1001}, Case{59.94, 60000, 1001}, Case{12.5, 25, 2}}) {
    const std::string path = dir / ("rate.mp4");
    auto writer = VideoWriter::Open(path, 64, 48, c.fps);
    EXPECT_EQ(writer->fps_numerator(), c.num) << c.fps;
    EXPECT_EQ(writer->fps_denominator(), c.den) << c.fps;
    writer->Close();
  }
}

TEST(VideoIo, OddSizeIsPaddedToEven) {
  test::TempDir dir;
  const std::string path = dir / "odd.mp4";
  {
    auto writer = VideoWriter::Open(path, 321, 241, 25.0, EncoderOptions{18, "veryfast"});
    EXPECT_EQ(writer->width(), 322);
    EXPECT_EQ(writer->height(), 242);
    EXPECT_EQ(writer->input_width(), 321);
    EXPECT_EQ(writer->input_height(), 241);
    EXPECT_TRUE(writer->padded());
    for (int t = 0; t < 10; ++t) writer->Write(Pattern(321, 241, t));
    writer->Close();
  }
  auto reader = VideoReader::Open(path);
  EXPECT_EQ(reader->info().width, 322);
  EXPECT_EQ(reader->info().height, 242);
  Image frame;
  int n = 0;
  while (reader->Read(&frame)) {
    ASSERT_EQ(frame.width, 322);
    ASSERT_EQ(frame.height, 242);
    Image expected = Pattern(321, 241, n);
    EXPECT_LT(MeanAbsDiff(frame, expected, 321, 241), 6.0);
    // The padding repeats the last column / row; the last real column is decoded too.
    EXPECT_LT(ColumnDiff(frame, 320, expected, 320), 8.0);
    EXPECT_LT(ColumnDiff(frame, 321, expected, 320), 8.0);
    EXPECT_LT(RowDiff(frame, 241, expected, 240), 8.0);
    ++n;
  }
  EXPECT_EQ(n, 10);

  auto even = VideoWriter::Open(dir / "even.mp4", 320, 240, 25.0);
  EXPECT_FALSE(even->padded());
}

TEST(VideoIo, WriteChecksFrameSize) {
  test::TempDir dir;
  auto writer = VideoWriter::Open(dir / "size.mp4", 64, 48, 25.0);
  EXPECT_THROW(writer->Write(Image(64, 50)), std::invalid_argument);
  Image broken(64, 48);
  broken.bgr.resize(10);
  EXPECT_THROW(writer->Write(broken), std::invalid_argument);
  writer->Write(Image(64, 48, 100));
  writer->Close();
  EXPECT_THROW(writer->Write(Image(64, 48)), std::logic_error);
}

TEST(VideoIo, DestructorFinishesTheFileAndCloseIsIdempotent) {
  test::TempDir dir;
  const std::string path = dir / "unclosed.mp4";
  {
    auto writer = VideoWriter::Open(path, 96, 64, 25.0);
    for (int t = 0; t < 12; ++t) writer->Write(Pattern(96, 64, t));
    EXPECT_TRUE(fs::exists(PartPath(path)));
    EXPECT_FALSE(fs::exists(path)) << "the final name appears only when the file is complete";
  }
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(PartPath(path)));
  auto reader = VideoReader::Open(path);
  Image frame;
  while (reader->Read(&frame)) {
  }
  EXPECT_EQ(reader->frames_read(), 12);

  const std::string twice = dir / "twice.mp4";
  auto writer = VideoWriter::Open(twice, 96, 64, 25.0);
  writer->Write(Pattern(96, 64, 0));
  writer->Close();
  writer->Close();
  EXPECT_EQ(writer->frames_written(), 1);
  EXPECT_TRUE(fs::exists(twice));
}

TEST(VideoIo, EncoderOptionsCheck) {
  std::string why;
  EXPECT_TRUE(EncoderOptions{}.Check(&why));
  EXPECT_FALSE((EncoderOptions{52, "veryfast"}.Check(&why)));
  EXPECT_NE(why.find("crf"), std::string::npos) << why;
  EXPECT_FALSE((EncoderOptions{23, "hyperfast"}.Check(&why)));
  EXPECT_NE(why.find("hyperfast"), std::string::npos) << why;
  test::TempDir dir;
  EXPECT_THROW(VideoWriter::Open(dir / "x.mp4", 64, 48, 25.0, EncoderOptions{-1, "veryfast"}), OptionError);
  EXPECT_FALSE(fs::exists(PartPath(dir / "x.mp4")));
}

TEST(VideoIo, WriterRejectsBadSizeAndRate) {
  test::TempDir dir;
  const std::string path = dir / "bad.mp4";
  EXPECT_NE(InputErrorMessage([&] { VideoWriter::Open(path, 0, 48, 25.0); }).find("OutputError: " + path),
            std::string::npos);
  EXPECT_NE(InputErrorMessage([&] { VideoWriter::Open(path, 64, 48, 0.0); }).find("OutputError: " + path),
            std::string::npos);
  EXPECT_NE(InputErrorMessage([&] { VideoWriter::Open(path, 64, 48, NAN); }).find("frame rate"), std::string::npos);
}

TEST(VideoIo, OpenMissingFile) {
  test::TempDir dir;
  const std::string path = dir / "nope.mp4";
  const std::string message = InputErrorMessage([&] { VideoReader::Open(path); });
  EXPECT_NE(message.find("InputError: " + path), std::string::npos) << message;
  EXPECT_NE(message.find("no such file"), std::string::npos) << message;
}

TEST(VideoIo, OpenTextFileAsVideo) {
  test::TempDir dir;
  for (const std::string name : {"notes.txt", "fake.mp4", "keypoints.csv"}) {
    const std::string path = dir / name;
    std::ofstream(path) << "frame,track,joint,x,y,confidence\n0,0,waist,312.5,240.1,0.93\nhello\n";
    const std::string message = InputErrorMessage([&] { VideoReader::Open(path); });
    EXPECT_NE(message.find("InputError: " + path), std::string::npos) << message;
    std::cout << "[ info ] " << message << "\n";
  }
}

TEST(VideoIo, OpenDirectory) {
  test::TempDir dir;
  const std::string message = InputErrorMessage([&] { VideoReader::Open(dir.path().string()); });
  EXPECT_NE(message.find("InputError: " + dir.path().string()), std::string::npos) << message;
  EXPECT_NE(message.find("directory"), std::string::npos) << message;
}

TEST(VideoIo, TruncatedFileEndsEarlyOrThrows) {
  test::TempDir dir;
  const std::string path = dir / "cut.mp4";
  WritePatternVideo(path, 320, 240, 25.0, 50);
  const auto size = fs::file_size(path);
  for (const double fraction : {0.5, 0.9, 0.1, 0.01}) {
    const std::string cut = dir / ("cut" + std::to_string(static_cast<int>(fraction * 100)) + ".mp4");
    fs::copy_file(path, cut, fs::copy_options::overwrite_existing);
    fs::resize_file(cut, static_cast<uintmax_t>(size * fraction));
    int64_t frames = -1;
    bool truncated = false;
    const std::string message = InputErrorMessage([&] {
      auto reader = VideoReader::Open(cut);
      Image frame;
      while (reader->Read(&frame)) {
      }
      frames = reader->frames_read();
      truncated = reader->truncated();
    });
    if (message == "no error") {
      EXPECT_LT(frames, 50) << fraction;
      EXPECT_TRUE(truncated) << fraction;
      std::cout << "[ info ] cut to " << fraction << ": ended early after " << frames << " frames\n";
    } else {
      EXPECT_NE(message.find("InputError: " + cut), std::string::npos) << message;
      std::cout << "[ info ] cut to " << fraction << ": " << message << "\n";
    }
  }
}

// Garbage in the middle of the media data: a decode error names the file and
// the frame (the decoder conceals some damage, so at least one of several
// corruptions must throw; none may crash).
TEST(VideoIo, CorruptMiddleThrowsWithFrameIndex) {
  test::TempDir dir;
  const std::string path = dir / "good.mp4";
  WritePatternVideo(path, 320, 240, 25.0, 50);
  const auto size = fs::file_size(path);
  int thrown = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const std::string bad = dir / ("bad" + std::to_string(trial) + ".mp4");
    fs::copy_file(path, bad, fs::copy_options::overwrite_existing);
    {
      std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(static_cast<std::streamoff>(size * (0.3 + 0.15 * trial)));
      std::mt19937 rng(trial);
      for (int i = 0; i < 3000; ++i) f.put(static_cast<char>(rng() & 0xff));
    }
    int64_t frames = -1;
    const std::string message = InputErrorMessage([&] {
      auto reader = VideoReader::Open(bad);
      Image frame;
      while (reader->Read(&frame)) {
      }
      frames = reader->frames_read();
    });
    if (message == "no error") {
      EXPECT_LE(frames, 50);
    } else {
      ++thrown;
      EXPECT_NE(message.find("InputError: " + bad), std::string::npos) << message;
      EXPECT_NE(message.find("frame "), std::string::npos) << message;
      if (thrown == 1) std::cout << "[ info ] " << message << "\n";
    }
  }
  EXPECT_GE(thrown, 1);
}

TEST(VideoIo, UnwritableOutputFolder) {
  test::TempDir dir;
  const std::string file = dir / "plain.txt";
  std::ofstream(file) << "not a folder\n";
  // A path under a regular file cannot be created, even by root.
  for (const std::string& path : {file + "/out.mp4", dir / "missing/sub/out.mp4"}) {
    const std::string message = InputErrorMessage([&] { VideoWriter::Open(path, 64, 48, 25.0); });
    EXPECT_NE(message.find("OutputError: " + path), std::string::npos) << message;
  }
  // The output path is a folder.
  const std::string message = InputErrorMessage([&] { VideoWriter::Open(dir.path().string(), 64, 48, 25.0); });
  EXPECT_NE(message.find("OutputError: " + dir.path().string()), std::string::npos) << message;
}

TEST(VideoIoShared, RealClipDecodes) {
  const std::string shared = test::SharedDir();
  if (shared.empty()) GTEST_SKIP() << "../shared is absent: skipping the real clip";
  const std::string path = test::SharedPath("data/realclips/raga-1person/short_video.mp4");
  if (!fs::exists(path)) GTEST_SKIP() << path << " is absent";
  Timer timer;
  auto reader = VideoReader::Open(path);
  EXPECT_EQ(reader->info().width, 1920);
  EXPECT_EQ(reader->info().height, 1080);
  EXPECT_NEAR(reader->info().fps, 25.0, 1e-6);
  Image frame;
  int64_t n = 0;
  while (reader->Read(&frame)) {
    ASSERT_EQ(frame.width, 1920);
    ASSERT_EQ(frame.height, 1080);
    ++n;
  }
  const double seconds = timer.Seconds();
  EXPECT_EQ(n, 125);
  EXPECT_EQ(reader->frames_read(), 125);
  EXPECT_FALSE(reader->truncated());
  std::cout << "[ info ] " << path << ": " << n << " frames of 1920x1080 decoded to BGR in " << seconds << " s ("
            << n / seconds << " fps)\n";
  ::testing::Test::RecordProperty("decode_seconds", std::to_string(seconds));
}

TEST(VideoIoShared, ReencodeRealClip1080pSpeed) {
  const std::string shared = test::SharedDir();
  if (shared.empty()) GTEST_SKIP() << "../shared is absent: skipping the real clip";
  const std::string path = test::SharedPath("data/realclips/raga-1person/short_video.mp4");
  if (!fs::exists(path)) GTEST_SKIP() << path << " is absent";
  test::TempDir dir;
  const std::string out = dir / "reencoded.mp4";
  constexpr int kFrames = 50;
  auto reader = VideoReader::Open(path);
  auto writer = VideoWriter::Open(out, 1920, 1080, reader->info().fps, EncoderOptions{23, "veryfast"});
  Image frame;
  double encode_seconds = 0;
  while (reader->frames_read() < kFrames && reader->Read(&frame)) {
    Timer timer;
    writer->Write(frame);
    encode_seconds += timer.Seconds();
  }
  Timer timer;
  writer->Close();
  encode_seconds += timer.Seconds();
  EXPECT_EQ(writer->frames_written(), kFrames);
  std::cout << "[ info ] encoded " << kFrames << " frames of 1920x1080 (crf 23, veryfast) in " << encode_seconds
            << " s: " << kFrames / encode_seconds << " fps\n";
  ::testing::Test::RecordProperty("encode_fps", std::to_string(kFrames / encode_seconds));

  auto check = VideoReader::Open(out);
  EXPECT_EQ(check->info().frame_count, kFrames);
  EXPECT_NEAR(check->info().fps, 25.0, 1e-6);
}

}  // namespace
}  // namespace plcr

namespace plcr {
namespace {

// The fixtures of tests/data/video (made by its make.sh from synthetic pictures).
std::string VideoFixture(const std::string& name) { return test::TestData("video/" + name); }

std::array<int, 3> Pixel(const Image& image, int x, int y) {
  const uint8_t* p = image.row(y) + 3 * x;
  return {p[0], p[1], p[2]};  // B, G, R
}

bool IsRed(const std::array<int, 3>& bgr) { return bgr[2] > 150 && bgr[0] < 80 && bgr[1] < 80; }
bool IsBlue(const std::array<int, 3>& bgr) { return bgr[0] > 150 && bgr[1] < 80 && bgr[2] < 80; }
bool IsDark(const std::array<int, 3>& bgr) { return bgr[0] < 60 && bgr[1] < 60 && bgr[2] < 60; }

// A 64x48 picture with a red box top-left, display matrix "rotate=90": shown
// (as ffmpeg shows it) 48x64 with the box bottom-left.
TEST(VideoIo, DisplayMatrixTurnsTheFrames) {
  auto reader = VideoReader::Open(VideoFixture("rotate90_64x48.mp4"));
  const VideoInfo& info = reader->info();
  EXPECT_EQ(info.coded_width, 64);
  EXPECT_EQ(info.coded_height, 48);
  EXPECT_EQ(info.rotation_degrees, 270);
  EXPECT_EQ(info.width, 48);
  EXPECT_EQ(info.height, 64);
  Image frame;
  int n = 0;
  while (reader->Read(&frame)) {
    ASSERT_EQ(frame.width, 48);
    ASSERT_EQ(frame.height, 64);
    EXPECT_TRUE(IsRed(Pixel(frame, 3, 60))) << "bottom-left, frame " << n;
    EXPECT_TRUE(IsDark(Pixel(frame, 3, 3))) << "top-left, frame " << n;
    EXPECT_TRUE(IsDark(Pixel(frame, 44, 3))) << "top-right, frame " << n;
    EXPECT_TRUE(IsDark(Pixel(frame, 44, 60))) << "bottom-right, frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 10);
  EXPECT_TRUE(reader->warnings().empty());
}

// The first 15 frames 1/30 s apart, the other 15 1/10 s apart: each frame's
// own time, not frame / average rate.
TEST(VideoIo, VariableFrameRateKeepsEachFramesTime) {
  auto reader = VideoReader::Open(VideoFixture("vfr_30frames.mp4"));
  EXPECT_LT(reader->info().fps, 20) << "the average rate (29 intervals in 1.9 s)";
  Image frame;
  std::vector<double> times;
  while (reader->Read(&frame)) times.push_back(reader->frame_time_seconds());
  ASSERT_EQ(times.size(), 30u);
  for (int n = 0; n < 30; ++n) {
    const double expected = n < 15 ? n / 30.0 : 0.5 + (n - 15) * 0.1;
    EXPECT_NEAR(times[n], expected, 1e-3) << "frame " << n;
  }

  // Written with those times, the overlay keeps them.
  test::TempDir dir;
  const std::string path = dir / "vfr_out.mp4";
  {
    auto writer = VideoWriter::Open(path, 64, 48, reader->info().fps);
    for (int n = 0; n < 30; ++n) writer->Write(Pattern(64, 48, n), times[n]);
    writer->Close();
  }
  auto back = VideoReader::Open(path);
  std::vector<double> back_times;
  while (back->Read(&frame)) back_times.push_back(back->frame_time_seconds());
  ASSERT_EQ(back_times.size(), 30u);
  for (int n = 0; n < 30; ++n) EXPECT_NEAR(back_times[n], times[n], 2e-3) << "frame " << n;
}

// Red 64x48, then blue 96x72 in the same stream: every frame comes at the
// first size, the blue ones scaled, and a warning says from which frame.
TEST(VideoIo, ResolutionChangeIsScaledToTheFirstSizeWithAWarning) {
  const std::string path = VideoFixture("size_change_64x48_96x72.ts");
  auto reader = VideoReader::Open(path);
  EXPECT_EQ(reader->info().width, 64);
  EXPECT_EQ(reader->info().height, 48);
  Image frame;
  int red = 0, blue = 0, first_blue = -1, n = 0;
  while (reader->Read(&frame)) {
    ASSERT_EQ(frame.width, 64);
    ASSERT_EQ(frame.height, 48);
    for (const auto& [x, y] : {std::pair{2, 2}, std::pair{61, 45}, std::pair{32, 24}}) {
      if (IsBlue(Pixel(frame, x, y)) && first_blue < 0) first_blue = n;
    }
    if (IsRed(Pixel(frame, 32, 24))) ++red;
    if (IsBlue(Pixel(frame, 32, 24)) && IsBlue(Pixel(frame, 61, 45))) ++blue;
    ++n;
  }
  EXPECT_GE(red, 3);
  EXPECT_GE(blue, 3);
  EXPECT_EQ(red + blue, n);
  // (The splice also leaves a damaged packet, which is decoded and reported too.)
  int size_warnings = 0;
  for (const std::string& w : reader->warnings()) {
    if (w.find("picture size") == std::string::npos) continue;
    ++size_warnings;
    EXPECT_EQ(w.rfind(path, 0), 0u) << w;
    EXPECT_NE(w.find(fmt::format("changes at frame {} (64x48 to 96x72)", first_blue)), std::string::npos) << w;
  }
  EXPECT_EQ(size_warnings, 1);
}

// The decoder's own error lines never reach stderr: a damaged stream that
// decodes (with concealment) reports them as a warning instead.
TEST(VideoIo, DecoderErrorsBecomeAWarningNotStderrLines) {
  test::TempDir dir;
  const std::string path = std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30/video.mp4";
  const auto size = fs::file_size(path);
  int warned = 0, decoded = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const std::string bad = dir / ("bad" + std::to_string(trial) + ".mp4");
    fs::copy_file(path, bad, fs::copy_options::overwrite_existing);
    {
      std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(static_cast<std::streamoff>(size * (0.3 + 0.1 * trial)));
      std::mt19937 rng(100 + trial);
      for (int i = 0; i < 400; ++i) f.put(static_cast<char>(rng() & 0xff));
    }
    testing::internal::CaptureStderr();
    std::vector<std::string> warnings;
    try {
      auto reader = VideoReader::Open(bad);
      Image frame;
      while (reader->Read(&frame)) {
      }
      warnings = reader->warnings();
      ++decoded;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).find(" @ 0x"), std::string::npos) << e.what();
    }
    const std::string stderr_text = testing::internal::GetCapturedStderr();
    EXPECT_EQ(stderr_text, "") << "trial " << trial;
    for (const std::string& w : warnings)
      if (w.find("the decoder reported") != std::string::npos) {
        ++warned;
        EXPECT_EQ(w.find(" @ 0x"), std::string::npos) << w;
        if (warned == 1) std::cout << "[ info ] " << w << "\n";
      }
  }
  EXPECT_GE(decoded, 1);
  EXPECT_GE(warned, 1);
}

}  // namespace
}  // namespace plcr
