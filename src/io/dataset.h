// Motion-capture datasets: one or more folders of BVH files, each with its
// manifest, read through the rig tables and subsampled to one pose rate.
// `plcr train`, `plcr eval` and `plcr bench` read their poses here.
#pragma once

#include "io/bvh.h"
#include "io/manifest.h"

#include <functional>
#include <string>
#include <vector>

namespace plcr {

// One set: a folder with <trial>.bvh (or bvh/<trial>.bvh) and its manifest.
struct DatasetSource {
  std::string data_dir;
  std::string manifest;  // "" = data_dir/manifest.csv or data_dir/../manifest.csv
  // > 0: this set's own pose rate in Hz (its weight in a mix of sets), in
  // place of the selection's; ignored when the selection gives a stride.
  double pose_rate = 0;

  // "DIR", "DIR:MANIFEST" (split at the last ':' when what follows ends in
  // .csv), either followed by "@HZ" (split at the last '@' when what follows
  // is a number: the set's own pose rate).
  static DatasetSource Parse(const std::string& text);
  std::string ToString() const;
};

// Which trials and frames of the sets are read.
struct DatasetSelection {
  std::vector<std::string> roles;       // manifest roles kept; empty = every role
  std::vector<std::string> categories;  // manifest categories kept; empty = every category
  // One pose rate for every set: a file at R Hz keeps every round(R / pose_rate)-th
  // frame (at least every frame: a file slower than the rate keeps them all).
  double pose_rate = 30.0;
  int stride = 0;  // > 0: keep every stride-th frame of every file instead of pose_rate

  bool Check(std::string* error) const;
  // The stride for a file whose frames are frame_time seconds apart
  // (source_rate > 0: that set's own pose rate instead of pose_rate).
  int StrideFor(double frame_time, double source_rate = 0) const;
  bool Keeps(const ManifestEntry& entry) const;
  std::string Describe() const;  // "roles main,opt; categories any; 30 Hz"
};

struct DatasetTrial {
  ManifestEntry entry;
  MotionClip clip;  // the kept frames; clip.frame_time is their spacing
  int source = 0;   // index into Dataset::sources
  int stride = 1;   // every stride-th frame of the file was kept
};

struct Dataset {
  std::vector<DatasetSource> sources;
  std::vector<DatasetTrial> trials;  // in the order of the sources and their manifests
  int NumPoses() const;
};

// One group number per rig name, in order of first appearance ("daz" 0, "h36m" 1, ...).
int RigGroup(const std::string& rig, std::vector<std::string>* rigs_seen);

// Reads the selected trials of every source, in order. Throws InputError
// naming the set and manifest line of a missing file, OptionError when the
// selection keeps nothing.
Dataset LoadDatasets(const std::vector<DatasetSource>& sources, const DatasetSelection& selection,
                     const std::function<void(const std::string&)>& progress = nullptr);

}  // namespace plcr
