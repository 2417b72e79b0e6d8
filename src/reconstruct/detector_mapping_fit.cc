#include "reconstruct/detector_mapping_fit.h"

#include "util/parallel.h"

#include <atomic>
#include <cmath>
#include <mutex>

namespace plcr {

std::vector<MappingFitRound> FitOffsetsByRounds(const ReconstructionModel& model, const ReconstructOptions& method,
                                                const std::vector<Observation>& detections,
                                                const std::vector<double>& box_heights, const std::string& layout,
                                                int rounds, const OffsetFitOptions& fit,
                                                const MappingFitProgress& progress) {
  std::vector<MappingFitRound> summary;
  KeypointOffsets offsets;
  offsets.layout = layout;
  const int total = static_cast<int>(detections.size());
  for (int round = 0; round <= rounds; ++round) {
    ReconstructOptions o = method;
    if (!offsets.IsZero()) o.keypoint_offsets = offsets;
    std::vector<ReconstructResult> results(detections.size());
    std::vector<char> ok(detections.size(), 0);
    std::atomic<int> done{0};
    std::mutex progress_mutex;
    ParallelForInCurrentArena(total, [&](int i) {
      ok[i] = Reconstruct(o, model, detections[i], &results[i]) ? 1 : 0;
      const int d = ++done;
      if (progress && (d % 50 == 0 || d == total)) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(round, d, total);
      }
    });
    MappingFitRound r;
    KeypointOffsetFitter fitter;
    for (size_t i = 0; i < detections.size(); ++i) {
      if (!ok[i] || !std::isfinite(results[i].reprojection_rmse)) continue;
      r.mean_reprojection_px += results[i].reprojection_rmse;
      r.mean_reprojection_per_box += results[i].reprojection_rmse / box_heights[i];
      ++r.detections;
      fitter.Add(results[i].joints_in_model, results[i].camera, detections[i]);
    }
    if (r.detections > 0) {
      r.mean_reprojection_px /= r.detections;
      r.mean_reprojection_per_box /= r.detections;
    }
    r.offsets = round < rounds ? fitter.Solve(fit) : offsets;
    r.offsets.layout = layout;
    summary.push_back(r);
    offsets = r.offsets;
  }
  return summary;
}

}  // namespace plcr
