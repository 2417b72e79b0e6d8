// BVH reader, forward kinematics, rig tables and T-pose detection.
//
// The reader has two parts: a whitespace tokenizer for the HIERARCHY (any
// whitespace, LF or CRLF, tokens tracked with their line), and a line-based
// scanner for the MOTION rows (one frame per line, numbers read with
// std::from_chars). Every problem in the input throws InputError with
// "file:line" and what was expected there.
#include "io/bvh.h"

#include "util/error.h"
#include "util/file.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <system_error>
#include <utility>

namespace plcr {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
// Joints nested deeper than this are refused: the parser recurses once per
// level (a file of 2,000 nested JOINTs overflowed the stack of the fuzz
// build), and real skeletons are a few dozen levels deep at most.
constexpr int kMaxJointDepth = 256;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
// Whitespace inside one line (a frame row).
bool IsRowSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Shortened token for messages (a garbage "token" can be very long).
std::string Quote(std::string_view token) {
  constexpr size_t kMax = 40;
  if (token.size() > kMax) return "'" + std::string(token.substr(0, kMax)) + "...'";
  return "'" + std::string(token) + "'";
}

const char* ChannelName(BvhChannel c) {
  switch (c) {
    case BvhChannel::kXposition: return "Xposition";
    case BvhChannel::kYposition: return "Yposition";
    case BvhChannel::kZposition: return "Zposition";
    case BvhChannel::kXrotation: return "Xrotation";
    case BvhChannel::kYrotation: return "Yrotation";
    case BvhChannel::kZrotation: return "Zrotation";
  }
  return "?";
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

std::optional<BvhChannel> ChannelFromName(std::string_view name) {
  static constexpr BvhChannel kAll[] = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition,
                                        BvhChannel::kXrotation, BvhChannel::kYrotation, BvhChannel::kZrotation};
  for (BvhChannel c : kAll) {
    if (EqualsIgnoreCase(name, ChannelName(c))) return c;
  }
  return std::nullopt;
}

enum class NumberStatus { kOk, kNotANumber, kNotFinite, kOutOfRange };

// Parses the whole token as a double (a leading '+' is allowed).
NumberStatus ParseDouble(std::string_view token, double* value) {
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (first != last && *first == '+') ++first;
  if (first == last) return NumberStatus::kNotANumber;
  auto [ptr, ec] = std::from_chars(first, last, *value);
  if (ec == std::errc::result_out_of_range && ptr == last) {
    // Underflow (e.g. 1e-320) is fine, overflow is not.
    const double v = std::strtod(std::string(first, last).c_str(), nullptr);
    if (!std::isfinite(v)) return NumberStatus::kOutOfRange;
    *value = v;
    return NumberStatus::kOk;
  }
  if (ec != std::errc() || ptr != last) return NumberStatus::kNotANumber;
  if (!std::isfinite(*value)) return NumberStatus::kNotFinite;
  return NumberStatus::kOk;
}

bool ParseNonNegativeInt(std::string_view token, long long* value) {
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (first != last && *first == '+') ++first;
  if (first == last) return false;
  auto [ptr, ec] = std::from_chars(first, last, *value);
  return ec == std::errc() && ptr == last && *value >= 0;
}

struct Token {
  std::string_view text;  // empty at end of file
  int line = 0;
  size_t end = 0;  // offset just past the token
};

class BvhParser {
 public:
  BvhParser(std::string_view text, const std::string& path) : text_(text), path_(path) {
    // UTF-8 byte order mark.
    if (text_.size() >= 3 && static_cast<unsigned char>(text_[0]) == 0xEF &&
        static_cast<unsigned char>(text_[1]) == 0xBB && static_cast<unsigned char>(text_[2]) == 0xBF) {
      pos_ = 3;
    }
  }

  BvhMotion Parse() {
    motion_.path = path_;
    Token tok = Next();
    if (tok.text != "HIERARCHY") {
      Fail(tok, "expected 'HIERARCHY' at the start of the file, got " + Describe(tok));
    }
    tok = Next();
    if (tok.text != "ROOT") Fail(tok, "expected 'ROOT' followed by a joint name, got " + Describe(tok));
    while (true) {
      ParseJoint(-1, tok, 0);
      tok = Next();
      if (tok.text == "ROOT") continue;
      if (tok.text == "MOTION") break;
      if (tok.text == "}") {
        Fail(tok, "unbalanced braces: '}' with no open joint (expected 'MOTION' after the hierarchy)");
      }
      if (tok.text.empty()) Fail(tok, "expected 'MOTION' after the hierarchy, got the end of the file");
      Fail(tok, "expected 'MOTION' after the hierarchy, got " + Describe(tok));
    }
    ParseMotion(tok);
    return std::move(motion_);
  }

 private:
  // ---- tokenizer --------------------------------------------------------
  Token Next() {
    Token t = Peek();
    pos_ = t.end;
    line_ = t.line;
    return t;
  }
  Token Peek() const {
    size_t p = pos_;
    int line = line_;
    while (p < text_.size() && IsSpace(text_[p])) {
      if (text_[p] == '\n') ++line;
      ++p;
    }
    // At the end of the file, report the line of the last token.
    if (p == text_.size()) return Token{std::string_view(), line_, p};
    size_t start = p;
    while (p < text_.size() && !IsSpace(text_[p])) ++p;
    return Token{text_.substr(start, p - start), line, p};
  }

  std::string Describe(const Token& t) const {
    return t.text.empty() ? std::string("the end of the file") : Quote(t.text);
  }
  [[noreturn]] void Fail(const Token& t, const std::string& what) const { Fail(t.line, what); }
  [[noreturn]] void Fail(int line, const std::string& what) const { throw InputError(FileLine(path_, line), what); }

  double ReadNumber(const std::string& what) {
    Token t = Next();
    double v = 0.0;
    switch (ParseDouble(t.text, &v)) {
      case NumberStatus::kOk: return v;
      case NumberStatus::kNotFinite: Fail(t, "expected a finite number (" + what + "), got " + Describe(t));
      case NumberStatus::kOutOfRange:
        Fail(t, "expected a number in the range of a double (" + what + "), got " + Describe(t));
      case NumberStatus::kNotANumber: break;
    }
    Fail(t, "expected a number (" + what + "), got " + Describe(t));
  }

  // ---- hierarchy --------------------------------------------------------
  // keyword: the ROOT or JOINT token (its line is where the joint opens);
  // depth: 0 for a ROOT.
  void ParseJoint(int parent, const Token& keyword, int depth) {
    if (depth > kMaxJointDepth) {
      Fail(keyword, "expected at most " + std::to_string(kMaxJointDepth) + " levels of nested JOINTs, got more (in '" +
                        motion_.joints[static_cast<size_t>(parent)].name + "')");
    }
    Token name = Next();
    if (name.text.empty() || name.text == "{" || name.text == "}") {
      Fail(name, "expected a joint name after '" + std::string(keyword.text) + "', got " + Describe(name));
    }
    const int index = static_cast<int>(motion_.joints.size());
    {
      BvhJoint joint;
      joint.name = std::string(name.text);
      joint.parent = parent;
      joint.first_channel = motion_.num_channels;
      motion_.joints.push_back(std::move(joint));
    }
    const std::string label = "joint '" + motion_.joints[index].name + "'";
    Token brace = Next();
    if (brace.text != "{") {
      Fail(brace, "expected '{' after '" + std::string(keyword.text) + " " + std::string(name.text) + "', got " +
                      Describe(brace));
    }
    bool has_offset = false;
    bool has_channels = false;
    while (true) {
      Token tok = Next();
      if (tok.text == "OFFSET") {
        if (has_offset) Fail(tok, "expected one OFFSET in " + label + ", got a second one");
        motion_.joints[index].offset = ReadOffset(label);
        has_offset = true;
      } else if (tok.text == "CHANNELS") {
        if (has_channels) Fail(tok, "expected one CHANNELS line in " + label + ", got a second one");
        ReadChannels(index, tok, label);
        has_channels = true;
      } else if (tok.text == "JOINT") {
        ParseJoint(index, tok, depth + 1);
      } else if (tok.text == "End") {
        Token site = Next();
        if (site.text != "Site") Fail(site, "expected 'Site' after 'End', got " + Describe(site));
        ParseEndSite(index);
      } else if (tok.text == "}") {
        if (!has_offset) Fail(tok, "expected an OFFSET in " + label + " before its closing '}'");
        return;
      } else if (tok.text.empty()) {
        Fail(tok, "unbalanced braces: expected '}' closing " + label + " (opened at line " +
                      std::to_string(brace.line) + "), got the end of the file");
      } else if (tok.text == "MOTION" || tok.text == "ROOT" || tok.text == "HIERARCHY") {
        Fail(tok, "unbalanced braces: expected '}' closing " + label + " (opened at line " +
                      std::to_string(brace.line) + "), got " + Describe(tok));
      } else {
        Fail(tok, "expected OFFSET, CHANNELS, JOINT, End Site or '}' in " + label + ", got " + Describe(tok));
      }
    }
  }

  void ParseEndSite(int parent) {
    const int index = static_cast<int>(motion_.joints.size());
    {
      BvhJoint joint;
      joint.name = motion_.joints[parent].name + "/End Site";
      joint.parent = parent;
      joint.first_channel = motion_.num_channels;
      joint.is_end_site = true;
      motion_.joints.push_back(std::move(joint));
    }
    const std::string label = "'" + motion_.joints[index].name + "'";
    Token brace = Next();
    if (brace.text != "{") Fail(brace, "expected '{' after 'End Site', got " + Describe(brace));
    bool has_offset = false;
    while (true) {
      Token tok = Next();
      if (tok.text == "OFFSET") {
        if (has_offset) Fail(tok, "expected one OFFSET in " + label + ", got a second one");
        motion_.joints[index].offset = ReadOffset(label);
        has_offset = true;
      } else if (tok.text == "}") {
        if (!has_offset) Fail(tok, "expected an OFFSET in " + label + " before its closing '}'");
        return;
      } else if (tok.text.empty() || tok.text == "MOTION" || tok.text == "ROOT" || tok.text == "JOINT") {
        Fail(tok, "unbalanced braces: expected '}' closing " + label + " (opened at line " +
                      std::to_string(brace.line) + "), got " + Describe(tok));
      } else {
        Fail(tok,
             "expected OFFSET or '}' in " + label + " (an End Site has no channels or children), got " + Describe(tok));
      }
    }
  }

  Eigen::Vector3d ReadOffset(const std::string& label) {
    Eigen::Vector3d v;
    static const char* kAxis[] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) v[i] = ReadNumber("OFFSET " + std::string(kAxis[i]) + " of " + label);
    return v;
  }

  void ReadChannels(int index, const Token& keyword, const std::string& label) {
    Token count_tok = Next();
    long long count = 0;
    if (!ParseNonNegativeInt(count_tok.text, &count) || count > 6) {
      Fail(count_tok,
           "expected the number of channels (0 to 6) after 'CHANNELS' in " + label + ", got " + Describe(count_tok));
    }
    BvhJoint& joint = motion_.joints[index];
    joint.first_channel = motion_.num_channels;
    for (long long i = 0; i < count; ++i) {
      Token t = Peek();
      std::optional<BvhChannel> ch = ChannelFromName(t.text);
      if (!ch) {
        const bool keyword_like = t.text.empty() || t.text == "JOINT" || t.text == "End" || t.text == "}" ||
                                  t.text == "{" || t.text == "OFFSET" || t.text == "CHANNELS" || t.text == "MOTION";
        if (t.line == keyword.line && !keyword_like) {
          Fail(t, "unknown channel name " + Quote(t.text) + " in " + label +
                      ", expected one of Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation");
        }
        Fail(keyword, "CHANNELS in " + label + " says " + std::to_string(count) + " but lists " + std::to_string(i) +
                          " channel names");
      }
      Next();
      if (std::find(joint.channels.begin(), joint.channels.end(), *ch) != joint.channels.end()) {
        Fail(t, "channel " + Quote(t.text) + " listed twice in " + label);
      }
      joint.channels.push_back(*ch);
    }
    Token after = Peek();
    if (after.line == keyword.line && ChannelFromName(after.text)) {
      Fail(keyword, "CHANNELS in " + label + " says " + std::to_string(count) + " but lists more channel names");
    }
    motion_.num_channels += static_cast<int>(count);
  }

  // ---- motion -----------------------------------------------------------
  void ParseMotion(const Token& motion_tok) {
    // "Frames: N" (also "Frames:N").
    Token frames_tok = Next();
    std::string_view count_text;
    if (frames_tok.text == "Frames:") {
      count_text = Next().text;
    } else if (frames_tok.text.size() > 7 && frames_tok.text.substr(0, 7) == "Frames:") {
      count_text = frames_tok.text.substr(7);
    } else {
      Fail(frames_tok.text.empty() ? motion_tok.line : frames_tok.line,
           "expected 'Frames:' followed by a count, got " + Describe(frames_tok));
    }
    long long num_frames = 0;
    if (!ParseNonNegativeInt(count_text, &num_frames) || num_frames > std::numeric_limits<int>::max()) {
      Fail(line_,
           "expected 'Frames:' followed by a count, got " +
               (count_text.empty() ? std::string("the end of the file") : "'Frames: " + std::string(count_text) + "'"));
    }
    const int frames_line = frames_tok.line;

    // "Frame Time: seconds".
    Token ft = Next();
    Token ft2 = ft.text == "Frame" ? Next() : Token{};
    if (ft.text != "Frame" || ft2.text != "Time:") {
      std::string got = ft.text.empty()      ? std::string("the end of the file")
                        : ft.text != "Frame" ? Quote(ft.text)
                                             : Quote("Frame " + std::string(ft2.text));
      Fail(ft.text.empty() ? frames_line : ft.line,
           "expected 'Frame Time:' followed by the seconds per frame, got " + got);
    }
    Token ft_value = Next();
    double frame_time = 0.0;
    if (ParseDouble(ft_value.text, &frame_time) != NumberStatus::kOk || frame_time <= 0.0) {
      Fail(ft_value.text.empty() ? ft.line : ft_value.line,
           "expected 'Frame Time:' followed by a positive number of seconds, got " + Describe(ft_value));
    }
    if (ft_value.line != ft.line) {
      Fail(ft.line, "expected 'Frame Time:' followed by the seconds per frame on the same line");
    }
    motion_.frame_time = frame_time;

    // The rest of the Frame Time line must be empty.
    const char* p = text_.data() + ft_value.end;
    const char* const end = text_.data() + text_.size();
    while (p < end && *p != '\n') {
      if (!IsRowSpace(*p)) {
        const char* q = p;
        while (q < end && !IsSpace(*q)) ++q;
        Fail(ft.line, "expected the end of the line after the frame time, got " + Quote(std::string_view(p, q - p)));
      }
      ++p;
    }

    const int nch = motion_.num_channels;
    // Do not trust a huge count for the reservation: a row takes >= 2 bytes per value.
    const size_t max_rows = static_cast<size_t>(end - p) / (2 * static_cast<size_t>(std::max(nch, 1))) + 1;
    motion_.frames.reserve(std::min(static_cast<size_t>(num_frames), max_rows));

    int line = ft.line;
    int last_row_line = ft.line;
    while (p < end) {
      // p is at a '\n'.
      ++p;
      ++line;
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
      if (eol == nullptr) eol = end;
      if (ParseRow(p, eol, line, static_cast<int>(num_frames), frames_line)) last_row_line = line;
      p = eol;
    }
    if (static_cast<long long>(motion_.frames.size()) < num_frames) {
      Fail(last_row_line, "expected " + std::to_string(num_frames) + " frame rows ('Frames: " +
                              std::to_string(num_frames) + "' on line " + std::to_string(frames_line) + "), found " +
                              std::to_string(motion_.frames.size()) + " before the end of the file");
    }
  }

  // One line of the MOTION section, [p, eol). Blank lines are skipped (false).
  bool ParseRow(const char* p, const char* eol, int line, int num_frames, int frames_line) {
    while (p < eol && IsRowSpace(*p)) ++p;
    if (p == eol) return false;
    const int frame = static_cast<int>(motion_.frames.size());
    if (frame >= num_frames) {
      Fail(line, "expected no more frame rows ('Frames: " + std::to_string(num_frames) + "' on line " +
                     std::to_string(frames_line) + "), got another row");
    }
    const int nch = motion_.num_channels;
    motion_.frames.emplace_back(static_cast<size_t>(nch));
    double* out = motion_.frames.back().data();
    int count = 0;
    while (p < eol) {
      const char* q = p;
      while (q < eol && !IsRowSpace(*q)) ++q;
      if (count < nch) {
        const std::string_view token(p, static_cast<size_t>(q - p));
        const NumberStatus status = ParseDouble(token, &out[count]);
        if (status != NumberStatus::kOk) {
          std::string where = "frame " + std::to_string(frame) + ", value " + std::to_string(count + 1) + " (" +
                              DescribeChannel(count) + ")";
          if (status == NumberStatus::kNotFinite) {
            Fail(line, where + ": expected a finite number, got " + Quote(token));
          } else if (status == NumberStatus::kOutOfRange) {
            Fail(line, where + ": expected a number in the range of a double, got " + Quote(token));
          }
          Fail(line, where + ": expected a number, got " + Quote(token));
        }
      }
      ++count;
      p = q;
      while (p < eol && IsRowSpace(*p)) ++p;
    }
    if (count != nch) {
      Fail(line, "frame " + std::to_string(frame) + " has " + std::to_string(count) + " values, expected " +
                     std::to_string(nch) + " (CHANNELS total)");
    }
    return true;
  }

  // "joint 'lShin' Xrotation" for value index k of a frame row.
  std::string DescribeChannel(int k) const {
    for (const BvhJoint& j : motion_.joints) {
      const int n = static_cast<int>(j.channels.size());
      if (k >= j.first_channel && k < j.first_channel + n) {
        return "joint '" + j.name + "' " + ChannelName(j.channels[k - j.first_channel]);
      }
    }
    return "channel " + std::to_string(k + 1);
  }

  std::string_view text_;
  const std::string& path_;
  size_t pos_ = 0;
  int line_ = 1;
  BvhMotion motion_;
};

// Elementary rotation about a coordinate axis (0 x, 1 y, 2 z), angle in degrees.
Eigen::Matrix3d AxisRotation(int axis, double degrees) {
  const double a = degrees * kDegToRad;
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d r;
  switch (axis) {
    case 0: r << 1, 0, 0, 0, c, -s, 0, s, c; break;
    case 1: r << c, 0, s, 0, 1, 0, -s, 0, c; break;
    default: r << c, -s, 0, s, c, 0, 0, 0, 1; break;
  }
  return r;
}

// Global rotation and position of every joint for one frame row.
void GlobalTransforms(const BvhMotion& m, const std::vector<double>& row, std::vector<Eigen::Matrix3d>* rotation,
                      std::vector<Eigen::Vector3d>* position) {
  const size_t n = m.joints.size();
  rotation->resize(n);
  position->resize(n);
  for (size_t j = 0; j < n; ++j) {
    const BvhJoint& joint = m.joints[j];
    Eigen::Vector3d t = joint.offset;
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    for (size_t k = 0; k < joint.channels.size(); ++k) {
      const double v = row[static_cast<size_t>(joint.first_channel) + k];
      switch (joint.channels[k]) {
        case BvhChannel::kXposition: t.x() += v; break;
        case BvhChannel::kYposition: t.y() += v; break;
        case BvhChannel::kZposition: t.z() += v; break;
        case BvhChannel::kXrotation: r = r * AxisRotation(0, v); break;
        case BvhChannel::kYrotation: r = r * AxisRotation(1, v); break;
        case BvhChannel::kZrotation: r = r * AxisRotation(2, v); break;
      }
    }
    if (joint.parent < 0) {
      (*rotation)[j] = r;
      (*position)[j] = t;
    } else {
      PLCR_CHECK(static_cast<size_t>(joint.parent) < j);
      const Eigen::Matrix3d& pr = (*rotation)[joint.parent];
      (*position)[j] = (*position)[joint.parent] + pr * t;
      (*rotation)[j] = pr * r;
    }
  }
}

// The BVH joints a rig source names with their weights: one joint, the mean of
// "a+b+...", or a weighted sum "a*0.7+b*0.3" (weights as written, summing to 1).
// Returns the names that do not exist in *missing (if given).
std::vector<std::pair<int, double>> ResolveSource(const BvhMotion& m, const std::string& source,
                                                  std::vector<std::string>* missing) {
  const int whole = m.FindJoint(source);
  if (whole >= 0) return {{whole, 1.0}};
  std::vector<std::pair<int, double>> terms;
  bool weighted = false;
  size_t start = 0;
  while (true) {
    const size_t plus = source.find('+', start);
    std::string name = source.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    double weight = 1.0;
    if (const size_t star = name.rfind('*'); star != std::string::npos) {
      weight = std::stod(name.substr(star + 1));  // rig tables are ours: a bad weight is a bug
      name.resize(star);
      weighted = true;
    }
    const int idx = m.FindJoint(name);
    if (idx >= 0) {
      terms.emplace_back(idx, weight);
    } else if (missing != nullptr) {
      missing->push_back(name);
    }
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  if (!weighted)
    for (auto& term : terms) term.second = 1.0 / static_cast<double>(terms.size());
  return terms;
}

std::vector<std::string> MissingJoints(const BvhMotion& m, const RigTable& rig) {
  std::vector<std::string> missing;
  for (const std::string& source : rig.source) {
    std::vector<std::string> here;
    ResolveSource(m, source, &here);
    for (std::string& name : here) {
      if (std::find(missing.begin(), missing.end(), name) == missing.end()) missing.push_back(std::move(name));
    }
  }
  return missing;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ", ";
    out += names[i];
  }
  return out;
}

// Angle above or below the horizontal plane (y up), degrees.
double ElevationDegrees(const Eigen::Vector3d& v) {
  const double horizontal = std::hypot(v.x(), v.z());
  return std::atan2(std::abs(v.y()), horizontal) / kDegToRad;
}

double AngleDegrees(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDegToRad;
}

bool ArmInTPose(const JointPositions& j, int shoulder, int elbow, int wrist, int other_shoulder) {
  constexpr double kMaxElevation = 20.0;     // degrees from the horizontal plane
  constexpr double kMaxElbowBend = 25.0;     // degrees between upper arm and forearm
  constexpr double kMaxFromSideways = 45.0;  // degrees between the arm and the shoulder line
  const Eigen::Vector3d upper = j.col(elbow) - j.col(shoulder);
  const Eigen::Vector3d fore = j.col(wrist) - j.col(elbow);
  if (upper.norm() < 1e-9 || fore.norm() < 1e-9) return false;
  if (ElevationDegrees(upper) > kMaxElevation || ElevationDegrees(fore) > kMaxElevation) return false;
  if (AngleDegrees(upper, fore) > kMaxElbowBend) return false;
  // The arm points outwards (away from the other shoulder), not forwards:
  // a frame with both arms stretched out in front is not a T-pose.
  Eigen::Vector3d outward = j.col(shoulder) - j.col(other_shoulder);
  Eigen::Vector3d upper_flat = upper;
  outward.y() = 0.0;
  upper_flat.y() = 0.0;
  if (outward.norm() < 1e-9 || upper_flat.norm() < 1e-9) return false;
  return AngleDegrees(upper_flat, outward) <= kMaxFromSideways;
}

}  // namespace

int BvhMotion::FindJoint(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<Eigen::Vector3d> BvhMotion::ForwardKinematics(int frame) const {
  PLCR_CHECK_MSG(frame >= 0 && static_cast<size_t>(frame) < frames.size(),
                 "frame " + std::to_string(frame) + " of " + std::to_string(frames.size()));
  std::vector<Eigen::Matrix3d> rotation;
  std::vector<Eigen::Vector3d> position;
  GlobalTransforms(*this, frames[static_cast<size_t>(frame)], &rotation, &position);
  return position;
}

BvhMotion ParseBvh(const std::string& text, const std::string& path) { return BvhParser(text, path).Parse(); }

BvhMotion ReadBvh(const std::string& path) { return ParseBvh(ReadFileToString(path), path); }

const std::vector<RigTable>& BuiltinRigs() {
  // Sources in the order of enum Joint: waist, spine, chest, neck, head,
  // head_top, r_shoulder, r_elbow, r_wrist, l_shoulder, l_elbow, l_wrist,
  // r_hip, r_knee, r_ankle, l_hip, l_knee, l_ankle.
  static const std::vector<RigTable> kRigs = {
      // cgspeed "Daz-friendly" conversion of the CMU database (cmu-bvh/).
      {"daz",
       {"hip", "abdomen", "chest", "neck", "head", "leftEye+rightEye", "rShldr", "rForeArm", "rHand", "lShldr",
        "lForeArm", "lHand", "rThigh", "rShin", "rFoot", "lThigh", "lShin", "lFoot"},
       1.0},
      // BVH made from the CMU ASF/AMC files with the ASF bone names; lengths
      // in ASF units (length 1/0.45 inch).
      {"cmu-asf",
       {"hip", "upperback", "thorax", "upperneck", "head", "head/End Site", "rhumerus", "rradius", "rwrist", "lhumerus",
        "lradius", "lwrist", "rfemur", "rtibia", "rfoot", "lfemur", "ltibia", "lfoot"},
       2.54 / 0.45},
      // The common MotionBuilder-style naming of the CMU BVH conversions.
      // Units are assumed to be centimetres (not verified on real files).
      {"motionbuilder",
       {"Hips", "Spine", "Spine1", "Neck1", "Head", "Head/End Site", "RightArm", "RightForeArm", "RightHand", "LeftArm",
        "LeftForeArm", "LeftHand", "RightUpLeg", "RightLeg", "RightFoot", "LeftUpLeg", "LeftLeg", "LeftFoot"},
       1.0},
      // Human3.6M as BVH (h36m-bvh/, the motion-prediction literature's 32-joint
      // skeleton, cm). There is no joint at chest height: chest is put on the
      // Spine1-Neck bone at the daz rig's fraction of its spine-neck distance
      // (abdomen-chest 11.7145 cm, chest-neck 22.2977 cm of the cgspeed files:
      // 0.3444 from Spine1). Neck is the neck base where the shoulders start,
      // Head the skull base, its End Site the top of the head; LeftArm is the
      // shoulder joint. No file starts with a T-pose (the rest pose has the arms up).
      {"h36m",
       {"Hips", "Spine1", "Spine1*0.6556+Neck*0.3444", "Neck", "Head", "Head/End Site", "RightArm", "RightForeArm",
        "RightHand", "LeftArm", "LeftForeArm", "LeftHand", "RightUpLeg", "RightLeg", "RightFoot", "LeftUpLeg",
        "LeftLeg", "LeftFoot"},
       1.0,
       /*leading_tpose=*/false},
  };
  return kRigs;
}

const RigTable& DetectRig(const BvhMotion& motion) {
  const std::vector<RigTable>& rigs = BuiltinRigs();
  size_t best = 0;
  std::vector<std::string> best_missing;
  for (size_t i = 0; i < rigs.size(); ++i) {
    std::vector<std::string> missing = MissingJoints(motion, rigs[i]);
    if (missing.empty()) return rigs[i];
    if (i == 0 || missing.size() < best_missing.size()) {
      best = i;
      best_missing = std::move(missing);
    }
  }
  std::vector<std::string> names;
  for (const RigTable& r : rigs) names.push_back(r.name);
  throw InputError(FileLine(motion.path, 0),
                   "expected the joints of a known rig (" + JoinNames(names) + "); the closest, '" + rigs[best].name +
                       "', lacks " + std::to_string(best_missing.size()) + " joint(s): " + JoinNames(best_missing));
}

bool IsTPose(const JointPositions& joints) {
  return ArmInTPose(joints, kRShoulder, kRElbow, kRWrist, kLShoulder) &&
         ArmInTPose(joints, kLShoulder, kLElbow, kLWrist, kRShoulder);
}

MotionClip ExtractJoints(const BvhMotion& motion, const RigTable& rig, TPosePolicy tpose) {
  // Resolve the sources once.
  std::array<std::vector<std::pair<int, double>>, kNumJoints> sources;
  for (int l = 0; l < kNumJoints; ++l) {
    std::vector<std::string> missing;
    sources[l] = ResolveSource(motion, rig.source[l], &missing);
    if (!missing.empty() || sources[l].empty()) {
      throw InputError(FileLine(motion.path, 0), "expected joint(s) " + JoinNames(missing) + " (rig '" + rig.name +
                                                     "' maps " + std::string(JointName(l)) + " to '" + rig.source[l] +
                                                     "'), the file has none");
    }
  }

  MotionClip clip;
  clip.path = motion.path;
  clip.rig = rig.name;
  clip.frame_time = motion.frame_time;
  clip.joints_in_world.reserve(motion.frames.size());

  std::vector<Eigen::Matrix3d> rotation;
  std::vector<Eigen::Vector3d> position;
  for (const std::vector<double>& row : motion.frames) {
    GlobalTransforms(motion, row, &rotation, &position);
    JointPositions joints;
    for (int l = 0; l < kNumJoints; ++l) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (const auto& [idx, weight] : sources[l]) sum += weight * position[static_cast<size_t>(idx)];
      joints.col(l) = sum * rig.centimetres_per_unit;
      if (!joints.col(l).allFinite())
        throw InputError(motion.path, "frame " + std::to_string(clip.joints_in_world.size()) + ": joint '" +
                                          std::string(JointName(l)) +
                                          "' is not finite (expected channel values whose transforms stay finite)");
    }
    clip.joints_in_world.push_back(joints);
  }

  bool drop = false;
  if (!clip.joints_in_world.empty()) {
    if (tpose == TPosePolicy::kDrop) drop = true;
    if (tpose == TPosePolicy::kAuto) drop = rig.leading_tpose && IsTPose(clip.joints_in_world.front());
  }
  if (drop) {
    clip.joints_in_world.erase(clip.joints_in_world.begin());
    clip.dropped_tpose = true;
  }
  return clip;
}

MotionClip LoadMotionClip(const std::string& path, TPosePolicy tpose) {
  const BvhMotion motion = ReadBvh(path);
  return ExtractJoints(motion, DetectRig(motion), tpose);
}

}  // namespace plcr
