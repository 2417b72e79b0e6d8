// Helpers shared by the tests: temporary folders, paths to fixtures and to
// ../shared, running the plcr executable.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <cstdio>
#include <cstdlib>
#include <sys/wait.h>
#include <unistd.h>

namespace plcr::test {

// The whole file, its bytes as they are ("" when it cannot be opened).
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes text to path as it is (binary), replacing the file.
inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// For MP4 / MOV files built box by box: a big-endian 32-bit word, and a box
// (32-bit size, type, payload).
inline std::string BigEndian32(uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>((v >> 16) & 0xff), static_cast<char>((v >> 8) & 0xff),
          static_cast<char>(v & 0xff)};
}
inline std::string Mp4Box(const std::string& type, const std::string& payload) {
  return BigEndian32(static_cast<uint32_t>(8 + payload.size())) + type + payload;
}

inline std::string TestData(const std::string& name) { return std::string(PLCR_TEST_DATA_DIR) + "/" + name; }

// Where the shared data is looked for: $PLCR_SHARED, else ../shared beside the
// checkout (whether or not it is there).
inline std::string SharedLocation() {
  if (const char* env = std::getenv("PLCR_SHARED"); env && *env) return env;
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(PLCR_SHARED_DIR, ec);
  return ec ? std::string(PLCR_SHARED_DIR) : p.string();
}
// SharedLocation() when it is a folder, "" when absent.
inline std::string SharedDir() {
  const std::string dir = SharedLocation();
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::string();
}
// A path in the shared data ("data/cmu-bvh/bvh"), under SharedLocation(), so a
// skip message names the folder that is missing.
inline std::string SharedPath(const std::string& relative) { return SharedLocation() + "/" + relative; }

// A fresh folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("plcr-") + (info ? std::string(info->test_suite_name()) + "-" + info->name() : "t");
    path_ = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command; its stdout and stderr (of every part of it) together.
inline CommandResult RunShell(const std::string& shell_command) {
  const std::string command = "( " + shell_command + " ) 2>&1";
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return result;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// Runs the plcr executable with arguments (a shell string).
inline CommandResult RunPlcr(const std::string& args) { return RunShell(std::string(PLCR_BINARY) + " " + args); }

// The rows of a simple CSV file (split at commas, no quotes), the header first.
inline std::vector<std::vector<std::string>> ReadCsvRows(const std::string& path) {
  std::istringstream in(ReadFile(path));
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

// A long keypoint CSV (frame,track,joint,x,y,confidence) of `frames` frames, one
// track: the bundled sample's 2D truth (150 frames) looped, confidence 1.
inline std::string LoopedSampleKeypointCsv(int frames) {
  const std::vector<std::vector<std::string>> truth =
      ReadCsvRows(std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30/truth_3d.csv");
  std::string csv = "frame,track,joint,x,y,confidence\n";
  for (int frame = 0; frame < frames; ++frame)
    for (size_t i = 1; i < truth.size(); ++i)
      if (std::stoi(truth[i][0]) == frame % 150)
        csv += std::to_string(frame) + ",0," + truth[i][2] + "," + truth[i][6] + "," + truth[i][7] + ",1\n";
  return csv;
}

// Starts the plcr executable with args (no shell) in the background, its stdout
// and stderr appended to log; own_group: in a process group of its own (so
// that kill(-pid, ...) reaches it and its children). Returns its pid.
inline pid_t SpawnPlcr(const std::vector<std::string>& args, const std::string& log, bool own_group = false) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (own_group) ::setpgid(0, 0);
    FILE* out = std::fopen(log.c_str(), "a");
    if (out) {
      ::dup2(fileno(out), 1);
      ::dup2(fileno(out), 2);
    }
    std::vector<char*> argv = {const_cast<char*>(PLCR_BINARY)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(PLCR_BINARY, argv.data());
    std::_Exit(127);
  }
  return pid;
}

}  // namespace plcr::test
