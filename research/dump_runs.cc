// Research dump (not part of the repo): per test pose, per method, every PMP
// run's features and its true error, for the eval protocol at noise 0.
#include "eval/metrics.h"
#include "eval/protocol.h"
#include "io/manifest.h"
#include "model/train.h"
#include "reconstruct/reconstruct.h"

#include <tbb/parallel_for.h>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <set>
#include <sstream>

using namespace plcr;

int main(int argc, char** argv) {
  const std::string data = argv[1];
  std::vector<std::string> methods;
  for (int i = 3; i < argc; ++i) methods.push_back(argv[i]);
  FILE* out = std::fopen(argv[2], "w");
  const auto manifest = ReadManifest(FindManifest(data, ""));
  const Dataset dataset = LoadDataset(data, manifest, "main", 4);
  std::vector<std::pair<std::string, std::string>> keys;
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& t : dataset.trials) {
    const std::string& c = t.entry.category;
    if (std::find(EvalCategories().begin(), EvalCategories().end(), c) == EvalCategories().end()) continue;
    auto k = std::make_pair(c, c == "climbing" ? std::string() : t.entry.subject);
    if (seen.insert(k).second) keys.push_back(k);
  }
  std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    auto ia = std::find(EvalCategories().begin(), EvalCategories().end(), a.first);
    auto ib = std::find(EvalCategories().begin(), EvalCategories().end(), b.first);
    return ia != ib ? ia < ib : a.second < b.second;
  });
  std::fprintf(out, "round,category,pose,method,rank,objective,relerr,anchor,depth,cam,elev,roll,scale,bonedev,m1,r2,bestnode,bm1,br2,run,pa,pbest,err\n");
  std::vector<ReconstructOptions> opts(methods.size());
  for (size_t m = 0; m < methods.size(); ++m) {
    ReconstructOptionsForMethod(methods[m], &opts[m]);
    opts[m].max_hypotheses = 1000;
  }
  std::mutex mu;
  for (size_t r = 0; r < keys.size(); ++r) {
    const auto& [category, subject] = keys[r];
    std::vector<JointPositions> train, test;
    std::vector<std::string> cats;
    for (const auto& t : dataset.trials) {
      const std::string& c = t.entry.category;
      const bool is_test = c == category && (category == "climbing" || t.entry.subject == subject);
      const bool trainable = c != "climbing" && std::find(EvalCategories().begin(), EvalCategories().end(), c) != EvalCategories().end();
      if (is_test) test.insert(test.end(), t.clip.joints_in_world.begin(), t.clip.joints_in_world.end());
      else if (trainable) {
        train.insert(train.end(), t.clip.joints_in_world.begin(), t.clip.joints_in_world.end());
        cats.insert(cats.end(), t.clip.joints_in_world.size(), c);
      }
    }
    TrainOptions to;
    const ReconstructionModel model(TrainModel(train, to, nullptr, nullptr, cats));
    const double scale = 300 / StandingHeight(model.model().skeleton);
    const auto& bl = model.model().skeleton.mean_bone_length();
    tbb::parallel_for(0, static_cast<int>(test.size()), [&](int i) {
      const JointPositions& truth = test[i];
      WeakPerspectiveCamera camera = ProtocolCamera(1, static_cast<int>(r), i, scale);
      camera.translation -= camera.Projection() * truth.rowwise().mean();
      Observation obs;
      obs.keypoints_in_image = camera.Project(truth);
      std::ostringstream s;
      for (size_t m = 0; m < methods.size(); ++m) {
        ReconstructResult res;
        Reconstruct(opts[m], model, obs, &res);
        for (size_t h = 0; h < res.hypotheses.size(); ++h) {
          const PoseHypothesis& hy = res.hypotheses[h];
          const PoseError e = EvaluatePose(hy.joints_in_model, truth);
          const Eigen::Matrix3d& R = hy.camera.rotation;
          const double elev = std::asin(std::clamp(-R(2, 1), -1.0, 1.0)) * 180 / M_PI;
          const double roll = std::atan2(R(0, 1), -R(1, 1)) * 180 / M_PI;
          double dev = 0, total = 0;
          for (const Bone& b : Bones()) {
            const double len = (hy.joints_in_model.col(b.child) - hy.joints_in_model.col(b.parent)).norm();
            const double ref = bl[b.child - 1];
            dev += (len - ref) * (len - ref);
            total += ref * ref;
          }
          const PoseModel& pm = model.model();
          auto maha = [&](int node, double* m1, double* r2) {
            const NodeBlock& b = pm.blocks[node];
            const int skip = b.has_mean_column ? 1 : 0;
            const Eigen::MatrixXd pcs = b.bases.rightCols(b.bases.cols() - skip);
            const Eigen::VectorXd var = b.variances.tail(b.variances.size() - skip);
            const Eigen::VectorXd off = ToPoseVector(hy.joints_in_model) - b.node_mean;
            const Eigen::VectorXd c = pcs.transpose() * off;
            *m1 = (c.array().square() / var.array().max(1e-12)).sum();
            *r2 = (off - pcs * c).squaredNorm();
          };
          auto ppca = [&](int node) {
            const NodeBlock& b = pm.blocks[node];
            const int skip = b.has_mean_column ? 1 : 0;
            const int k = static_cast<int>(b.variances.size()) - skip;
            const Eigen::VectorXd var = b.variances.tail(k);
            const double total = var.sum() / std::max(b.explained_variance, 1e-6);
            const double res = std::max(total * (1 - b.explained_variance) / std::max(1, kPoseDim - k), 1e-6 * total);
            double a, b2;
            maha(node, &a, &b2);
            return a + b2 / res + var.array().max(1e-12).log().sum() + (kPoseDim - k) * std::log(res);
          };
          double pa = hy.anchor_node >= 0 ? ppca(hy.anchor_node) : 0, pbest = 1e300;
          for (int nd = 0; nd < pm.NumNodes(); ++nd) pbest = std::min(pbest, ppca(nd));
          double m1 = -1, r2 = -1, bm1 = -1, br2 = -1;
          int bestnode = -1;
          if (hy.anchor_node >= 0) maha(hy.anchor_node, &m1, &r2);
          {
            double best = 1e300;
            for (int nd = 0; nd < pm.NumNodes(); ++nd) {
              double a, b2;
              maha(nd, &a, &b2);
              if (b2 < best) { best = b2; bestnode = nd; bm1 = a; br2 = b2; }
            }
          }
          char buf[512];
          std::snprintf(buf, sizeof buf, "%zu,%s,%d,%s,%zu,%.6g,%.6g,%d,%d,%d,%.3f,%.3f,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%d,%.6g,%.6g,%.6g\n", r, category.c_str(), i,
                        methods[m].c_str(), h, hy.objective, hy.relative_error, hy.anchor_node,
                        hy.anchor_node >= 0 ? model.model().nodes[hy.anchor_node].depth : -1, hy.camera_candidate,
                        elev, roll, hy.camera.scale / scale, std::sqrt(dev / total), m1, r2, bestnode, bm1, br2, hy.run, pa, pbest, e.max_joint);
          s << buf;
        }
      }
      std::lock_guard<std::mutex> lock(mu);
      std::fputs(s.str().c_str(), out);
    });
    std::fprintf(stderr, "round %zu done\n", r);
  }
  std::fclose(out);
}
