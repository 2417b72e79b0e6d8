#include "io/model_file.h"

#include "util/option_names.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <limits>
#include <mutex>
#include <optional>

namespace plcr {
namespace {

constexpr char kMagic[8] = {'P', 'L', 'C', 'R', 'M', 'O', 'D', 'L'};
constexpr size_t kHeaderSize = 32;
// The fewest bytes an item takes in the payload (see Payload()): a block with
// one basis; a node with an empty leaf reason and no children; a category
// block with an empty name; a length-prefixed string.
constexpr size_t kMinStringBytes = 4;
constexpr size_t kMinBlockBytes = 4 + 1 + 8 + 8 * kPoseDim + 8 * kPoseDim + 8;
constexpr size_t kMinNodeBytes = 4 + 4 + 4 + 8 + kMinStringBytes + 4 + kMinBlockBytes;
constexpr size_t kMinCategoryBlockBytes = kMinStringBytes + 4 + kMinBlockBytes;

class Writer {
 public:
  void U8(uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void U32(uint32_t v) {
    for (int i = 0; i < 4; ++i) U8(static_cast<uint8_t>(v >> (8 * i)));
  }
  void I32(int32_t v) { U32(static_cast<uint32_t>(v)); }
  void U64(uint64_t v) {
    for (int i = 0; i < 8; ++i) U8(static_cast<uint8_t>(v >> (8 * i)));
  }
  void F64(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    U64(bits);
  }
  void Str(const std::string& s) {
    U32(static_cast<uint32_t>(s.size()));
    out_ += s;
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, size_t begin, const std::string& path) : bytes_(bytes), pos_(begin), path_(path) {}
  void Need(size_t n, const std::string& field) {
    if (bytes_.size() - pos_ < n)
      Fail(field, fmt::format("file ends early: needs {} bytes, {} left (truncated file?)", n, bytes_.size() - pos_));
  }
  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(fmt::format("{}: byte {}", path_, pos_), fmt::format("{}: {}", field, what));
  }
  uint8_t U8(const std::string& field) {
    Need(1, field);
    return static_cast<uint8_t>(bytes_[pos_++]);
  }
  uint32_t U32(const std::string& field) {
    Need(4, field);
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<uint8_t>(bytes_[pos_ + i])) << (8 * i);
    pos_ += 4;
    return v;
  }
  int32_t I32(const std::string& field) { return static_cast<int32_t>(U32(field)); }
  uint64_t U64(const std::string& field) {
    Need(8, field);
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(bytes_[pos_ + i])) << (8 * i);
    pos_ += 8;
    return v;
  }
  double F64(const std::string& field) {
    const uint64_t bits = U64(field);
    double v;
    std::memcpy(&v, &bits, 8);
    if (!std::isfinite(v)) {
      pos_ -= 8;
      Fail(field, "is not a finite number");
    }
    return v;
  }
  // A count of items that take at least min_bytes_each bytes each in the
  // rest of the file: refused when above max or when the rest of the file
  // cannot hold that many (so nothing is allocated for a count the file does
  // not back).
  uint32_t Count(const std::string& field, uint32_t max, size_t min_bytes_each = 0) {
    const uint32_t v = U32(field);
    if (v > max) {
      pos_ -= 4;
      Fail(field, fmt::format("count {} is larger than the limit {}", v, max));
    }
    if (static_cast<uint64_t>(v) * min_bytes_each > bytes_.size() - pos_) {
      pos_ -= 4;
      Fail(field, fmt::format("count {} needs at least {} bytes, {} left (truncated or corrupted file?)", v,
                              static_cast<uint64_t>(v) * min_bytes_each, bytes_.size() - pos_ - 4));
    }
    return v;
  }
  std::string Str(const std::string& field) {
    const uint32_t size = Count(field + " length", 1 << 20);
    Need(size, field);
    std::string s = bytes_.substr(pos_, size);
    pos_ += size;
    return s;
  }
  size_t pos() const { return pos_; }
  size_t size() const { return bytes_.size(); }

 private:
  const std::string& bytes_;
  size_t pos_;
  const std::string& path_;
};

void WriteBlock(Writer& w, const NodeBlock& block) {
  w.U32(static_cast<uint32_t>(block.bases.cols()));
  w.U8(block.has_mean_column ? 1 : 0);
  w.F64(block.explained_variance);
  for (int k = 0; k < kPoseDim; ++k) w.F64(block.node_mean[k]);
  for (Eigen::Index c = 0; c < block.bases.cols(); ++c)
    for (int k = 0; k < kPoseDim; ++k) w.F64(block.bases(k, c));
  for (Eigen::Index c = 0; c < block.variances.size(); ++c) w.F64(block.variances[c]);
}

NodeBlock ReadBlock(Reader& r, const std::string& field) {
  NodeBlock block;
  const uint32_t cols = r.Count(field + " block size", kPoseDim + 1);
  if (cols == 0) r.Fail(field + " block size", "is 0");
  block.has_mean_column = r.U8(field + " mean-column flag") != 0;
  block.explained_variance = r.F64(field + " explained variance");
  for (int k = 0; k < kPoseDim; ++k) block.node_mean[k] = r.F64(field + " mean");
  block.bases.resize(kPoseDim, cols);
  for (uint32_t c = 0; c < cols; ++c)
    for (int k = 0; k < kPoseDim; ++k) block.bases(k, c) = r.F64(field + " bases");
  block.variances.resize(cols);
  for (uint32_t c = 0; c < cols; ++c) block.variances[c] = r.F64(field + " variances");
  return block;
}

std::string Payload(const PoseModel& model) {
  Writer w;
  for (double l : model.skeleton.mean_bone_length()) w.F64(l);
  for (const Eigen::Vector3d& d : model.skeleton.rigid_direction_in_parent())
    for (int k = 0; k < 3; ++k) w.F64(d[k]);
  for (int k = 0; k < kPoseDim; ++k) w.F64(model.global_mean[k]);
  w.U32(static_cast<uint32_t>(model.nodes.size()));
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    const PoseTreeNode& node = model.nodes[i];
    w.I32(node.parent);
    w.I32(node.depth);
    w.I32(node.num_poses);
    w.F64(node.estimated_subspaces);
    w.Str(std::string(Name(node.leaf_reason)));
    w.U32(static_cast<uint32_t>(node.children.size()));
    for (int c : node.children) w.I32(c);
    WriteBlock(w, model.blocks[i]);
  }
  w.U32(static_cast<uint32_t>(model.category_blocks.size()));
  for (const CategoryBlock& c : model.category_blocks) {
    w.Str(c.category);
    w.I32(c.num_poses);
    WriteBlock(w, c.block);
  }
  w.U32(static_cast<uint32_t>(model.training_options.size()));
  for (const auto& [key, value] : model.training_options) {
    w.Str(key);
    w.Str(value);
  }
  w.I32(model.data.num_trials);
  w.I32(model.data.num_poses);
  w.I32(model.data.stride);
  w.U32(static_cast<uint32_t>(model.data.poses_per_category.size()));
  for (const auto& [category, count] : model.data.poses_per_category) {
    w.Str(category);
    w.I32(count);
  }
  w.U32(static_cast<uint32_t>(model.data.trials.size()));
  for (const std::string& t : model.data.trials) w.Str(t);
  w.U32(static_cast<uint32_t>(model.metadata.size()));
  for (const auto& [key, value] : model.metadata) {
    w.Str(key);
    w.Str(value);
  }
  return std::move(w.bytes());
}

uint64_t Fnv1a(const std::string& bytes) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace

uint32_t Crc32(const void* data, size_t size) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t crc = 0xFFFFFFFFu;
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

std::string SerializeModel(const PoseModel& model) {
  const std::string invalid = model.Validate();
  PLCR_CHECK_MSG(invalid.empty(), "refusing to write an invalid model: " + invalid);
  const std::string payload = Payload(model);
  Writer header;
  for (char c : kMagic) header.U8(static_cast<uint8_t>(c));
  header.U32(kModelFormatVersion);
  header.U32(0);  // flags
  header.U64(payload.size());
  header.U32(Crc32(payload.data(), payload.size()));
  header.U32(0);  // reserved
  PLCR_CHECK(header.bytes().size() == kHeaderSize);
  return header.bytes() + payload;
}

PoseModel DeserializeModel(const std::string& bytes, const std::string& path) {
  if (bytes.size() < kHeaderSize)
    throw InputError(
        path, fmt::format("not a plcr model: {} bytes, shorter than the {}-byte header", bytes.size(), kHeaderSize));
  if (std::memcmp(bytes.data(), kMagic, 8) != 0)
    throw InputError(path + ": byte 0", "not a plcr model (expected the magic 'PLCRMODL')");
  Reader header(bytes, 8, path);
  const uint32_t version = header.U32("format version");
  if (version < 1 || version > kModelFormatVersion)
    throw InputError(path + ": byte 8", fmt::format("model format version {} is not supported (this plcr reads "
                                                    "versions 1 to {}); retrain it with this plcr",
                                                    version, kModelFormatVersion));
  header.U32("flags");
  const uint64_t payload_size = header.U64("payload size");
  const uint32_t crc = header.U32("checksum");
  if (payload_size != bytes.size() - kHeaderSize)
    throw InputError(path, fmt::format("the header says {} payload bytes, the file has {} (truncated or padded)",
                                       payload_size, bytes.size() - kHeaderSize));
  const uint32_t actual = Crc32(bytes.data() + kHeaderSize, payload_size);
  if (actual != crc)
    throw InputError(
        path, fmt::format("checksum mismatch (header {:08x}, contents {:08x}): the file is corrupted", crc, actual));

  Reader r(bytes, kHeaderSize, path);
  PoseModel model;
  std::array<double, kNumBones> lengths{};
  std::array<Eigen::Vector3d, kNumBones> directions;
  for (int b = 0; b < kNumBones; ++b) {
    lengths[b] = r.F64(fmt::format("skeleton bone {} length", b));
    if (lengths[b] < 0) r.Fail("skeleton", "negative bone length");
  }
  for (int b = 0; b < kNumBones; ++b)
    for (int k = 0; k < 3; ++k) directions[b][k] = r.F64(fmt::format("skeleton rigid direction {}", b));
  model.skeleton = SkeletonNormalizer(lengths, directions);
  for (int k = 0; k < kPoseDim; ++k) model.global_mean[k] = r.F64("global mean");
  const uint32_t num_nodes = r.Count("node count", 1 << 20, kMinNodeBytes);
  if (num_nodes == 0) r.Fail("node count", "is 0, a model needs at least the root");
  model.nodes.resize(num_nodes);
  model.blocks.resize(num_nodes);
  for (uint32_t i = 0; i < num_nodes; ++i) {
    const std::string field = fmt::format("node {}", i);
    PoseTreeNode& node = model.nodes[i];
    node.parent = r.I32(field + " parent");
    node.depth = r.I32(field + " depth");
    node.num_poses = r.I32(field + " pose count");
    node.estimated_subspaces = r.F64(field + " subspace estimate");
    const std::string reason = r.Str(field + " leaf reason");
    const std::optional<LeafReason> leaf_reason = LeafReasonFromName(reason);
    if (!leaf_reason) r.Fail(field + " leaf reason", fmt::format("unknown: '{}'", reason));
    node.leaf_reason = *leaf_reason;
    const uint32_t children = r.Count(field + " child count", num_nodes, 4);
    for (uint32_t c = 0; c < children; ++c) node.children.push_back(r.I32(field + " child"));
    model.blocks[i] = ReadBlock(r, field);
  }
  const uint32_t num_categories = r.Count("category block count", 4096, kMinCategoryBlockBytes);
  for (uint32_t i = 0; i < num_categories; ++i) {
    CategoryBlock c;
    c.category = r.Str("category block name");
    c.num_poses = r.I32("category " + c.category + " pose count");
    c.block = ReadBlock(r, "category " + c.category);
    model.category_blocks.push_back(std::move(c));
  }
  const uint32_t num_options = r.Count("option count", 4096, 2 * kMinStringBytes);
  for (uint32_t i = 0; i < num_options; ++i) {
    std::string key = r.Str("option name");
    model.training_options[key] = r.Str("option " + key);
  }
  model.data.num_trials = r.I32("data trial count");
  model.data.num_poses = r.I32("data pose count");
  model.data.stride = r.I32("data stride");
  const uint32_t categories = r.Count("category count", 4096, kMinStringBytes + 4);
  for (uint32_t i = 0; i < categories; ++i) {
    std::string c = r.Str("category name");
    model.data.poses_per_category[c] = r.I32("category " + c + " poses");
  }
  const uint32_t trials = r.Count("trial list count", 1 << 20, kMinStringBytes);
  for (uint32_t i = 0; i < trials; ++i) model.data.trials.push_back(r.Str("trial id"));
  if (version >= 2) {
    const uint32_t entries = r.Count("metadata count", 4096, 2 * kMinStringBytes);
    for (uint32_t i = 0; i < entries; ++i) {
      std::string key = r.Str("metadata name");
      model.metadata[key] = r.Str("metadata " + key);
    }
  }
  if (r.pos() != r.size())
    r.Fail("end of model", fmt::format("{} unexpected bytes after the last field", r.size() - r.pos()));
  const std::string invalid = model.Validate();
  if (!invalid.empty()) throw InputError(path, "invalid model: " + invalid);
  return model;
}

void WriteModel(const PoseModel& model, const std::string& path) { WriteFileAtomically(path, SerializeModel(model)); }

PoseModel ReadModel(const std::string& path) { return DeserializeModel(ReadFileToString(path), path); }

namespace {

struct ModelDirs {
  std::mutex mutex;
  std::vector<std::string> dirs;
};
ModelDirs& GivenModelDirs() {
  static ModelDirs* const dirs = new ModelDirs;  // never destroyed: looked up while the process exits
  return *dirs;
}

}  // namespace

void SetBundledModelDirs(std::vector<std::string> dirs) {
  ModelDirs& given = GivenModelDirs();
  const std::lock_guard<std::mutex> lock(given.mutex);
  given.dirs = std::move(dirs);
}

std::string BundledModelDir() {
  if (const char* env = std::getenv("PLCR_MODEL_DIR"); env && *env) return env;
  namespace fs = std::filesystem;
  {
    ModelDirs& given = GivenModelDirs();
    const std::lock_guard<std::mutex> lock(given.mutex);
    if (!given.dirs.empty()) {
      std::error_code ec;
      for (const std::string& dir : given.dirs)
        if (fs::is_directory(dir, ec)) return dir;
      return given.dirs.back();
    }
  }
  const fs::path bin = ExecutableDir();
  // The build tree: <build>/models (CMake links it to the source tree's models/);
  // installed: <prefix>/bin/plcr and <prefix>/share/plcr/models.
  const fs::path build_tree = bin / "models", installed = (bin / ".." / "share" / "plcr" / "models").lexically_normal();
  std::error_code ec;
  return fs::is_directory(build_tree, ec) ? build_tree.string() : installed.string();
}

std::vector<std::string> BundledModelNames() {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(BundledModelDir(), ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == kModelExtension) names.push_back(it->path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string DefaultModelPath() {
  if (const char* env = std::getenv("PLCR_MODEL"); env && *env) return env;
  return BundledModelDir() + "/default.plcr";
}

bool LooksLikeModelPath(const std::string& name_or_path) {
  const std::string_view extension = kModelExtension;
  return name_or_path.find('/') != std::string::npos ||
         (name_or_path.size() > extension.size() &&
          name_or_path.compare(name_or_path.size() - extension.size(), extension.size(), extension) == 0);
}

std::string ResolveModelPath(const std::string& name_or_path, const std::string& option) {
  namespace fs = std::filesystem;
  if (name_or_path.empty()) return DefaultModelPath();
  std::error_code ec;
  // A bundled model's name means the bundled model, whatever the working
  // folder holds: a file or folder "default" there is ./default.
  if (!LooksLikeModelPath(name_or_path)) {
    if (name_or_path == "default") return DefaultModelPath();
    const std::string bundled = BundledModelDir() + "/" + name_or_path + std::string(kModelExtension);
    if (fs::is_regular_file(bundled, ec)) return bundled;
  }
  if (fs::exists(name_or_path, ec)) return name_or_path;
  const std::vector<std::string> names = BundledModelNames();
  throw OptionError(
      option.empty() ? OptionName("model") : option,
      fmt::format("'{}' is neither a model file nor a bundled model (bundled in {}: {})", name_or_path,
                  BundledModelDir(), names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
}

std::string ModelId(const PoseModel& model) { return fmt::format("{:016x}", Fnv1a(Payload(model))); }

}  // namespace plcr
