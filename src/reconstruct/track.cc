#include "reconstruct/track.h"

#include "reconstruct/detector_mapping.h"

#include <cmath>

namespace plcr {

JointPositions ToViewFrame(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                           const Eigen::Vector2d& image_centre) {
  JointPositions view;
  const Eigen::Matrix3d& r = camera.rotation;
  const Eigen::Vector2d offset = (camera.translation - image_centre) / camera.scale;
  for (int l = 0; l < kNumJoints; ++l) {
    const Eigen::Vector3d c = r * joints_in_model.col(l);
    view.col(l) = Eigen::Vector3d(c.x() + offset.x(), -c.y() - offset.y(), -c.z());
  }
  return view;
}

Eigen::Vector2d ViewToImage(const JointPositions& joints_in_view, int l, double scale, const Eigen::Vector2d& centre) {
  return {centre.x() + scale * joints_in_view(0, l), centre.y() - scale * joints_in_view(1, l)};
}

double ViewReprojectionError(const JointPositions& joints_in_view, double scale, const Eigen::Vector2d& centre,
                             const Observation& observation) {
  double sum = 0, weight = 0;
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = observation.weights[l];
    if (!(w > 0)) continue;
    sum += w * (ViewToImage(joints_in_view, l, scale, centre) - observation.keypoints_in_image.col(l)).squaredNorm();
    weight += w;
  }
  return weight > 0 ? std::sqrt(sum / weight) : std::numeric_limits<double>::quiet_NaN();
}

JointPositions FitViewTranslation(const JointPositions& joints_in_view, double scale, const Eigen::Vector2d& centre,
                                  const Observation& observation) {
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();
  double weight = 0;
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = observation.weights[l];
    if (!(w > 0)) continue;
    residual += w * (observation.keypoints_in_image.col(l) - ViewToImage(joints_in_view, l, scale, centre));
    weight += w;
  }
  if (!(weight > 0) || !(scale > 0)) return joints_in_view;
  residual /= weight;
  JointPositions moved = joints_in_view;
  moved.row(0).array() += residual.x() / scale;
  moved.row(1).array() -= residual.y() / scale;
  return moved;
}

JointPositions WithBoneLengths(const JointPositions& joints, const std::array<double, kNumBones>& mean_length,
                               const BodyScales& body) {
  const std::array<double, kNumBones> group_scale = BoneScales(body);
  std::array<double, kNumBones> scale;
  for (int b = 0; b < kNumBones; ++b) {
    const double length = (joints.col(b + 1) - joints.col(JointParent(b + 1))).norm();
    scale[b] = length > 1e-9 ? mean_length[b] * group_scale[b] / length : 1.0;
  }
  return ScaleBones(joints, scale);
}

void TrackWarmStart::Update(int frame, bool ok, const ReconstructResult& result) {
  have_ = ok;
  warm_.anchor_node = result.anchor_node;
  warm_.camera = result.camera;
  warm_.score = result.score;
  last_frame_ = frame;
}

BodyScales TrackBody::Add(const BodyScales& frame_body) {
  for (int g = 0; g < kNumBodyGroups; ++g) log_sum_[g] += std::log(frame_body[g]);
  ++frames_;
  BodyScales mean;
  for (int g = 0; g < kNumBodyGroups; ++g) mean[g] = std::exp(log_sum_[g] / frames_);
  return mean;
}

JointsOneEuro::JointsOneEuro(const OneEuroParameters& parameters) {
  for (auto& f : filters_) f = OneEuroFilter(parameters);
}

void JointsOneEuro::Filter(JointPositions* joints, double dt) {
  for (int i = 0; i < kPoseDim; ++i) joints->data()[i] = filters_[i].Filter(joints->data()[i], dt);
}

void JointsOneEuro::Reset() {
  for (auto& f : filters_) f.Reset();
}

bool TrackOptions::Check(std::string* error) const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (smoothing && !(positive(one_euro.min_cutoff) && std::isfinite(one_euro.beta) && one_euro.beta >= 0 &&
                     positive(one_euro.derivative_cutoff))) {
    *error = "track.one_euro: min_cutoff and derivative_cutoff must be > 0 and beta >= 0";
    return false;
  }
  return true;
}

TrackReconstructor::TrackReconstructor(const ReconstructionModel& model, const ReconstructOptions& reconstruct,
                                       const TrackOptions& options, const Eigen::Vector2d& image_centre)
    : model_(model),
      reconstruct_(reconstruct),
      options_(options),
      image_centre_(image_centre),
      filter_(options.one_euro) {
  std::string why;
  if (!options_.Check(&why)) throw std::invalid_argument(why);
}

TrackStep TrackReconstructor::Step(int frame, double time_s, const Observation& observation) {
  TrackStep out;
  const WarmStart* warm = options_.warm_start ? warm_.For(frame) : nullptr;
  out.ok = Reconstruct(reconstruct_, model_, observation, &out.result, warm);
  if (options_.warm_start) warm_.Update(frame, out.ok, out.result);
  if (!out.ok) {
    filter_.Reset();
    last_time_s_ = time_s;
    return out;
  }
  const ReconstructResult& r = out.result;
  out.joints_in_view = ToViewFrame(r.joints_in_model, r.camera, image_centre_);
  out.reprojection_error = r.reprojection_rmse;
  if (options_.track_body) {
    const Observation fitted = reconstruct_.keypoint_offsets
                                   ? ToModelJoints(observation, r.camera, *reconstruct_.keypoint_offsets)
                                   : observation;
    const BodyScales body = body_.Add(FitBodyScales(r.joints_in_model, r.camera, fitted, BodyFitOptions{}));
    out.joints_in_view =
        FitViewTranslation(WithBoneLengths(out.joints_in_view, model_.model().skeleton.mean_bone_length(), body),
                           r.camera.scale, image_centre_, fitted);
    out.reprojection_error = ViewReprojectionError(out.joints_in_view, r.camera.scale, image_centre_, fitted);
  }
  if (options_.smoothing) filter_.Filter(&out.joints_in_view, time_s - last_time_s_);
  last_time_s_ = time_s;
  return out;
}

}  // namespace plcr
