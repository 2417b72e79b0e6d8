// The extension plcr._plcr (docs/python.md): load_model and Model.lift on numpy
// arrays (the library calls of plcr lift), read_keypoints (the io layer's
// readers), run_video (RunVideoPipeline; summary.json as a dict). plcr's
// errors become plcr.Error and its subclasses with the same messages. The GIL
// is released during the work, which runs on a thread of its own while the
// calling thread watches for Ctrl-C (KeyboardInterrupt, once the work has
// stopped: video outputs closed as complete up to the last frame written).
#include "io/keypoints.h"
#include "io/mapping_file.h"
#include "io/model_file.h"
#include "pipeline/video_pipeline.h"
#include "reconstruct/reconstruct.h"
#include "skeleton/skeleton.h"
#include "util/cancel.h"
#include "util/error.h"
#include "util/limits.h"
#include "util/option_names.h"
#include "util/parallel.h"

#include <dlfcn.h>
#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace py = pybind11;
using namespace py::literals;

namespace plcr {
namespace {

// ---- errors ----

// plcr.Error (RuntimeError) and its subclasses, made at import.
struct ErrorTypes {
  py::object error, input, option, output;
};
ErrorTypes& Errors() {
  static ErrorTypes* const types = new ErrorTypes;  // never destroyed: may be used while Python exits
  return *types;
}

py::object NewErrorType(py::module_& m, const char* name, py::tuple bases, const char* doc) {
  const std::string qualified = std::string("plcr.") + name;
  py::object type =
      py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr));
  if (!type) throw py::error_already_set();
  m.attr(name) = type;
  return type;
}

void MakeErrorTypes(py::module_& m) {
  ErrorTypes& e = Errors();
  e.error = NewErrorType(m, "Error", py::make_tuple(py::handle(PyExc_RuntimeError)),
                         "An error of plcr (a RuntimeError); `where` names the file, line or option.");
  e.input = NewErrorType(m, "InputError", py::make_tuple(e.error),
                         "A bad input: a file missing, unreadable or malformed (the message names it).");
  e.option = NewErrorType(m, "OptionError", py::make_tuple(e.input, py::handle(PyExc_ValueError)),
                          "A bad option value (also a ValueError).");
  e.output = NewErrorType(m, "OutputError", py::make_tuple(e.input, py::handle(PyExc_OSError)),
                          "An output that could not be written (also an OSError).");
}

void RaiseError(const py::object& type, const char* what, const std::string& where) {
  py::object error = type(what);
  error.attr("where") = where;
  PyErr_SetObject(type.ptr(), error.ptr());
}

// util/error.h's types to plcr's Python ones, the most derived first.
void TranslateErrors(std::exception_ptr thrown) {
  try {
    if (thrown) std::rethrow_exception(thrown);
  } catch (const OutputError& e) {
    RaiseError(Errors().output, e.what(), e.where());
  } catch (const OptionError& e) {
    RaiseError(Errors().option, e.what(), e.where());
  } catch (const InputError& e) {
    RaiseError(Errors().input, e.what(), e.where());
  }
}

// ---- helpers ----

// A path argument: str or os.PathLike.
std::string PathArgument(py::handle value) { return py::str(py::module_::import("os").attr("fspath")(value)); }

// Runs work(cancel) on a thread of its own; this thread waits without the
// GIL and checks for signals every 50 ms. Ctrl-C cancels the token, and once
// work has returned the KeyboardInterrupt is raised (work's result dropped).
template <class Work>
auto RunInterruptible(Work work) -> decltype(work(CancelToken())) {
  CancelToken cancel;
  auto result = std::async(std::launch::async, [&work, &cancel] { return work(cancel); });
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    while (result.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      if (interrupted) continue;
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {  // the handler raised (KeyboardInterrupt): it stays set
        interrupted = true;
        cancel.Cancel();
      }
    }
  }
  if (interrupted) throw py::error_already_set();
  return result.get();
}

std::string ShapeText(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < array.ndim(); ++d) text += (d ? ", " : "") + std::to_string(array.shape(d));
  return text + (array.ndim() == 1 ? ",)" : ")");
}

// value as a T; TypeError naming the argument and what it takes otherwise.
template <class T>
T CastArgument(py::handle value, const char* name, const char* expected) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(fmt::format("{}: expected {}, got {}", name, expected, std::string(py::repr(value))));
  }
}

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// value as a C-ordered float64 array of shape (N, tail...); TypeError when it
// is not numeric, ValueError naming the shapes when it has another.
DoubleArray ArrayArgument(py::handle value, const char* name, const std::vector<py::ssize_t>& tail,
                          const std::string& expected) {
  py::object converted;
  try {
    converted = py::module_::import("numpy").attr("asarray")(value, "dtype"_a = "float64");
  } catch (py::error_already_set& e) {
    throw py::type_error(fmt::format("{}: expected a numeric array of shape {}, got a {} ({})", name, expected,
                                     std::string(py::str(py::type::of(value).attr("__name__"))), e.what()));
  }
  DoubleArray array = DoubleArray::ensure(converted);
  if (!array) throw py::type_error(fmt::format("{}: expected a numeric array of shape {}", name, expected));
  bool fits = array.ndim() == static_cast<py::ssize_t>(tail.size()) + 1;
  for (size_t d = 0; fits && d < tail.size(); ++d) fits = array.shape(static_cast<py::ssize_t>(d) + 1) == tail[d];
  if (!fits) throw py::value_error(fmt::format("{}: expected shape {}, got {}", name, expected, ShapeText(array)));
  return array;
}

// ---- the model and lift ----

struct Model {
  std::string path;
  std::shared_ptr<const ReconstructionModel> reconstruction;
  std::string id;

  const PoseModel& pose_model() const { return reconstruction->model(); }
  std::optional<std::string> Metadata(const std::string& key) const {
    const auto it = pose_model().metadata.find(key);
    return it != pose_model().metadata.end() ? std::optional<std::string>(it->second) : std::nullopt;
  }
  std::string Name() const { return Metadata("name").value_or(std::filesystem::path(path).stem().string()); }
};

// load_model: the --model lookup of the CLI (io/model_file.h ResolveModelPath).
Model LoadModel(py::handle name_or_path) {
  const std::string given = name_or_path.is_none() ? std::string() : PathArgument(name_or_path);
  py::gil_scoped_release release;
  Model model;
  model.path = ResolveModelPath(given);
  PoseModel pose_model = ReadModel(model.path);
  model.id = ModelId(pose_model);
  model.reconstruction = std::make_shared<const ReconstructionModel>(std::move(pose_model));
  return model;
}

// The observations of points (N, 18, 2) and confidence (N, 18) or None, as
// plcr lift makes them of its CSV: joints under min_confidence (or at 0)
// missing; a non-finite point is missing too (numpy's way to say so).
std::vector<Observation> LiftObservations(py::handle points_value, py::handle confidence_value, double min_confidence) {
  const DoubleArray points = ArrayArgument(points_value, "points", {kNumJoints, 2}, "(N, 18, 2)");
  std::optional<DoubleArray> confidence;
  if (!confidence_value.is_none()) {
    confidence = ArrayArgument(confidence_value, "confidence", {kNumJoints}, "(N, 18)");
    if (confidence->shape(0) != points.shape(0))
      throw py::value_error(fmt::format("confidence: expected shape ({}, 18) as points {}, got {}", points.shape(0),
                                        ShapeText(points), ShapeText(*confidence)));
  }
  auto p = points.unchecked<3>();
  std::vector<Observation> observations(static_cast<size_t>(points.shape(0)));
  for (py::ssize_t i = 0; i < points.shape(0); ++i) {
    Observation& o = observations[static_cast<size_t>(i)];
    for (int l = 0; l < kNumJoints; ++l) {
      double weight = confidence ? confidence->at(i, l) : 1.0;
      if (!(weight >= 0))
        throw py::value_error(fmt::format("confidence[{}, {}] = {}: confidences are >= 0 (0 = missing)", i, l, weight));
      const double x = p(i, l, 0), y = p(i, l, 1);
      if (std::isfinite(x) && std::isfinite(y) &&
          (std::abs(x) > kMaxAbsKeypointValue || std::abs(y) > kMaxAbsKeypointValue))
        throw py::value_error(
            fmt::format("points[{}, {}] = ({}, {}) is out of range (abs > {:g})", i, l, x, y, kMaxAbsKeypointValue));
      if (!std::isfinite(x) || !std::isfinite(y) || weight < min_confidence || weight <= 0) weight = 0;
      o.keypoints_in_image.col(l) = weight > 0 ? Eigen::Vector2d(x, y) : Eigen::Vector2d::Zero();
      o.weights[l] = std::min(weight, 1.0);
    }
  }
  return observations;
}

// Reconstructs every frame as plcr lift does one track: cold, frames in
// parallel; with the warm start, in order from the previous frame (a frame's
// runs in parallel), cold again after a failed frame. Stops at cancel.
std::vector<ReconstructResult> LiftFrames(ReconstructOptions options, const ReconstructionModel& model,
                                          const std::vector<Observation>& observations, bool warm_start, int threads,
                                          const CancelToken& cancel) {
  std::vector<ReconstructResult> results(observations.size());
  const int count = static_cast<int>(observations.size());
  if (!warm_start) {
    ParallelFor(count, ResolveThreads(threads), [&](int i) {
      if (!cancel.cancelled()) Reconstruct(options, model, observations[i], &results[i]);
    });
    return results;
  }
  options.parallel_runs = true;
  RunInArena(ResolveThreads(threads), [&] {
    WarmStart previous;
    const WarmStart* warm = nullptr;
    for (int i = 0; i < count && !cancel.cancelled(); ++i) {
      const bool ok = Reconstruct(options, model, observations[i], &results[i], warm);
      if (ok) {
        previous.anchor_node = results[i].anchor_node;
        previous.camera = results[i].camera;
        warm = &previous;
      } else {
        warm = nullptr;
      }
    }
  });
  return results;
}

// The reconstruction options of a method name and a mapping file (None or a path), as plcr lift's.
ReconstructOptions LiftOptions(const std::string& method, py::handle mapping, double min_confidence, int threads) {
  ReconstructOptions options;
  std::string why;
  if (!ReconstructOptionsForMethod(method, &options, &why)) throw OptionError("method", why);
  if (!(min_confidence >= 0 && min_confidence <= 1))
    throw OptionError("min_confidence",
                      fmt::format("must be in [0, 1] (a detector's confidence), got {}", min_confidence));
  if (threads < 0) throw OptionError("threads", "must be >= 0 (0 = all cores)");
  if (!mapping.is_none()) options.keypoint_offsets = ReadKeypointMapping(PathArgument(mapping)).offsets;
  return options;
}

py::tuple LiftResults(const std::vector<ReconstructResult>& results) {
  const auto n = static_cast<py::ssize_t>(results.size());
  py::array_t<double> poses({n, py::ssize_t{kNumJoints}, py::ssize_t{3}});
  py::array_t<double> rotation({n, py::ssize_t{3}, py::ssize_t{3}}), translation({n, py::ssize_t{2}});
  py::array_t<double> scale(n), error(n);
  py::array_t<int> anchor(n);
  py::array_t<bool> success(n);
  py::list status;
  auto pose = poses.mutable_unchecked<3>();
  auto r = rotation.mutable_unchecked<3>();
  auto t = translation.mutable_unchecked<2>();
  const double nan = std::nan("");
  for (py::ssize_t i = 0; i < n; ++i) {
    const ReconstructResult& result = results[static_cast<size_t>(i)];
    for (int l = 0; l < kNumJoints; ++l)
      for (int k = 0; k < 3; ++k) pose(i, l, k) = result.success ? result.joints_in_model(k, l) : nan;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) r(i, a, b) = result.success ? result.camera.rotation(a, b) : nan;
    for (int a = 0; a < 2; ++a) t(i, a) = result.success ? result.camera.translation(a) : nan;
    scale.mutable_at(i) = result.success ? result.camera.scale : nan;
    error.mutable_at(i) = result.reprojection_rmse;
    anchor.mutable_at(i) = result.anchor_node;
    success.mutable_at(i) = result.success;
    status.append(result.success ? "ok" : TerminationName(result.termination));
  }
  py::dict cameras("rotation"_a = rotation, "scale"_a = scale, "translation"_a = translation,
                   "reprojection_error"_a = error, "anchor"_a = anchor, "success"_a = success, "status"_a = status);
  return py::make_tuple(poses, cameras);
}

py::tuple Lift(const Model& model, py::handle points, py::handle confidence, const std::string& method, bool warm_start,
               py::handle mapping, double min_confidence, int threads) {
  const ReconstructOptions options = LiftOptions(method, mapping, min_confidence, threads);
  const std::vector<Observation> observations = LiftObservations(points, confidence, min_confidence);
  const std::vector<ReconstructResult> results = RunInterruptible([&](const CancelToken& cancel) {
    return LiftFrames(options, *model.reconstruction, observations, warm_start, threads, cancel);
  });
  return LiftResults(results);
}

// ---- read_keypoints ----

KeypointReadOptions ReadOptions(py::handle layout, py::handle image_size, double min_confidence) {
  KeypointReadOptions options;
  options.min_confidence = min_confidence;
  if (!layout.is_none()) {
    const std::string name = py::str(layout);
    options.layout = KeypointLayoutFromName(name);
    if (!options.layout)
      throw OptionError(OptionName("read.layout"), "expected " + KeypointLayoutNames() + ", got '" + name + "'");
  }
  if (!image_size.is_none()) {
    const auto size = CastArgument<std::pair<int, int>>(image_size, "image_size", "(width, height) in pixels");
    options.image_width = size.first;
    options.image_height = size.second;
  }
  std::string why;
  if (!options.Check(&why)) throw OptionError("read_keypoints", why);
  return options;
}

KeypointFormat FormatArgument(const std::string& name) {
  const std::optional<KeypointFormat> format = KeypointFormatFromName(name);
  if (!format)
    throw OptionError(OptionName("video.format"), "expected " + KeypointFormatNames() + ", got '" + name + "'");
  return *format;
}

py::dict SequenceDict(const KeypointSequence& sequence) {
  py::list frames;
  for (const KeypointFrame& frame : sequence.frames) {
    py::list people;
    for (const Detection& d : frame.people) {
      py::array_t<double> points({py::ssize_t{kNumJoints}, py::ssize_t{2}}), confidence(py::ssize_t{kNumJoints});
      auto p = points.mutable_unchecked<2>();
      for (int l = 0; l < kNumJoints; ++l) {
        p(l, 0) = d.observation.keypoints_in_image(0, l);
        p(l, 1) = d.observation.keypoints_in_image(1, l);
        confidence.mutable_at(l) = d.observation.weights[l];
      }
      people.append(py::dict("points"_a = points, "confidence"_a = confidence, "track"_a = d.track));
    }
    frames.append(py::dict("frame"_a = frame.frame, "people"_a = people));
  }
  return py::dict("source"_a = sequence.source, "format"_a = std::string(KeypointFormatName(sequence.format)),
                  "layout"_a = std::string(KeypointLayoutName(sequence.layout)), "tracked"_a = sequence.tracked,
                  "confidences_clamped"_a = sequence.clamps.count, "frames"_a = frames);
}

py::dict ReadKeypointsArgument(py::handle path, const std::string& format, py::handle layout, py::handle image_size,
                               double min_confidence) {
  const std::string file = PathArgument(path);
  const KeypointFormat keypoint_format = FormatArgument(format);
  const KeypointReadOptions options = ReadOptions(layout, image_size, min_confidence);
  KeypointSequence sequence;
  {
    py::gil_scoped_release release;
    sequence = ReadKeypoints(file, keypoint_format, options);
  }
  return SequenceDict(sequence);
}

// ---- run_video ----

// export: "bvh,trc" or a list of "bvh", "trc" (empty: neither).
void SetExports(py::handle exports, VideoOptions* options) {
  std::vector<std::string> items;
  if (py::isinstance<py::str>(exports)) {
    const std::string text = py::str(exports);
    for (size_t start = 0; start < text.size();) {
      const size_t comma = std::min(text.find(',', start), text.size());
      items.push_back(text.substr(start, comma - start));
      start = comma + 1;
    }
  } else {
    items = CastArgument<std::vector<std::string>>(exports, "export", "\"bvh,trc\" or a list of \"bvh\", \"trc\"");
  }
  options->write_bvh = options->write_trc = false;
  for (const std::string& item : items) {
    if (item == "bvh")
      options->write_bvh = true;
    else if (item == "trc")
      options->write_trc = true;
    else
      throw OptionError("export", "expected bvh, trc or both (\"bvh,trc\", [\"bvh\", \"trc\"]), got '" + item + "'");
  }
}

struct VideoArguments {
  py::handle keypoints, out, video, model, fps, exports, mapping, focal_px;
  std::string format, method, frame;
  bool write_video, no_video, smoothing, warm_start;
  int threads;
  double min_confidence;
};

VideoOptions VideoOptionsOf(const VideoArguments& a) {
  VideoOptions o;
  o.keypoints = PathArgument(a.keypoints);
  o.out_dir = PathArgument(a.out);
  if (!a.video.is_none()) o.video = PathArgument(a.video);
  if (!a.model.is_none()) o.model = PathArgument(a.model);
  o.format = FormatArgument(a.format);
  o.method = a.method;
  o.mapping = a.mapping.is_none() ? "none" : PathArgument(a.mapping);
  if (!a.fps.is_none()) o.fps = CastArgument<double>(a.fps, "fps", "frames per second or None");
  SetExports(a.exports, &o);
  o.write_video = a.write_video && !a.no_video;
  o.smoothing = a.smoothing;
  o.warm_start = a.warm_start;
  o.threads = a.threads;
  o.read.min_confidence = a.min_confidence;
  const std::optional<OutputFrame> frame = OutputFrameFromName(a.frame);
  if (!frame) throw OptionError("frame", "expected world, camera or view, got '" + a.frame + "'");
  o.world.frame = *frame;
  if (!a.focal_px.is_none()) {
    o.world.focal_px = CastArgument<double>(a.focal_px, "focal_px", "pixels or None");
    o.world.focal_from_metadata = false;
  }
  std::string why;
  if (!o.Check(&why)) throw OptionError("run_video", why);
  return o;
}

py::dict RunVideo(const VideoArguments& arguments) {
  VideoOptions options = VideoOptionsOf(arguments);
  const VideoSummary summary = RunInterruptible([&](const CancelToken& cancel) {
    options.cancel = cancel;
    return RunVideoPipeline(options);
  });
  // The mismatches plcr video prints on stderr: the outputs are complete, but perhaps not what was meant.
  for (const std::string& w : summary.warnings)
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) != 0) throw py::error_already_set();
  return py::module_::import("json").attr("loads")(summary.ToJson(options).dump());
}

// ---- the module ----

// The bundled models from this module's file, as the executable finds them from its own.
void FindBundledModels() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&FindBundledModels), &info) == 0 || info.dli_fname == nullptr) return;
  const std::filesystem::path here = std::filesystem::path(info.dli_fname).parent_path();
  SetBundledModelDirs({(here / PLCR_PYTHON_BUILD_MODELS).lexically_normal().string(),
                       (here / PLCR_PYTHON_INSTALLED_MODELS).lexically_normal().string()});
}

// The messages name options by their Python keyword.
void NameOptionsAsInPython() {
  for (const auto& [field, name] : std::vector<std::pair<const char*, const char*>>{
           {"model", "model"},
           {"keypoint_mapping", "mapping"},
           {"read.image_size", "image_size"},
           {"read.layout", "layout"},
           {"video.keypoints", "keypoints"},
           {"video.out_dir", "out"},
           {"video.video", "video"},
           {"video.fps", "fps"},
           {"video.format", "format"},
           {"video.method", "method"},
           {"video.threads", "threads"},
           {"world.focal_px", "focal_px"},
       })
    SetOptionName(field, name);
}

void AddModel(py::module_& m) {
  py::class_<Model>(m, "Model", "A plcr model (load_model): the pose tree and dictionaries, read-only.")
      .def_property_readonly("name", &Model::Name, "the model's name (its metadata, else the file's stem)")
      .def_property_readonly("path", [](const Model& model) { return model.path; })
      .def_property_readonly(
          "id", [](const Model& model) { return model.id; }, "16 hex digits of its contents")
      .def_property_readonly("license", [](const Model& model) { return model.Metadata("license"); })
      .def_property_readonly("sources", [](const Model& model) { return model.Metadata("sources"); })
      .def_property_readonly("metadata", [](const Model& model) { return model.pose_model().metadata; })
      .def_property_readonly("num_nodes", [](const Model& model) { return model.pose_model().NumNodes(); })
      .def_property_readonly("joint_names",
                             [](const Model&) {
                               std::vector<std::string> names;
                               for (int l = 0; l < kNumJoints; ++l) names.emplace_back(JointName(l));
                               return names;
                             })
      .def("lift", &Lift, "points"_a, "confidence"_a = py::none(), py::kw_only(), "method"_a = "default",
           "warm_start"_a = false, "mapping"_a = py::none(), "min_confidence"_a = 0.0, "threads"_a = 0,
           "3D poses (N, 18, 3), model frame, cm (as plcr lift writes) and the cameras of points (N, 18, 2), "
           "pixels, in the model's joint order; confidence (N, 18) or None (all 1). Returns (poses, cameras): "
           "cameras a dict of rotation (N, 3, 3), scale (N,), translation (N, 2), reprojection_error (N,) px, "
           "anchor (N,), success (N,) and status (a list). A failed frame is NaN, its status says why.")
      .def("__repr__", [](const Model& model) {
        return fmt::format("<plcr.Model '{}' {} ({})>", model.Name(), model.id, model.path);
      });
}

void AddFunctions(py::module_& m) {
  m.def("load_model", &LoadModel, "name_or_path"_a = "default",
        "A bundled model by name (\"default\", \"wide-research\") or a model file, as plcr's --model.");
  m.def("bundled_model_dir", &BundledModelDir, "The folder of the bundled models ($PLCR_MODEL_DIR overrides it).");
  m.def("read_keypoints", &ReadKeypointsArgument, "path"_a, "format"_a = "auto", py::kw_only(), "layout"_a = py::none(),
        "image_size"_a = py::none(), "min_confidence"_a = 0.05,
        "2D keypoints of a detector's file or folder (the formats of plcr video --format), mapped to the model's "
        "18 joints: a dict of source, format, layout, tracked, confidences_clamped and frames (each a dict of "
        "frame and people: points (18, 2) px, confidence (18,) with 0 = missing, track, -1 = untracked).");
  m.def(
      "run_video",
      [](py::handle keypoints, py::handle out, py::handle video, py::handle model, py::handle fps,
         const std::string& format, py::handle exports, bool write_video, bool no_video, bool smoothing, int threads,
         const std::string& method, py::handle mapping, const std::string& frame, bool warm_start, py::handle focal_px,
         double min_confidence) {
        return RunVideo({keypoints, out, video, model, fps, exports, mapping, focal_px, format, method, frame,
                         write_video, no_video, smoothing, warm_start, threads, min_confidence});
      },
      "keypoints"_a, "out"_a, "video"_a = py::none(), "model"_a = "default", py::kw_only(), "fps"_a = py::none(),
      "format"_a = "auto", "export"_a = "bvh", "write_video"_a = true, "no_video"_a = false, "smoothing"_a = true,
      "threads"_a = 0, "method"_a = "default", "mapping"_a = "auto", "frame"_a = "world", "warm_start"_a = true,
      "focal_px"_a = py::none(), "min_confidence"_a = 0.05,
      "plcr video: the overlay, trajectories.csv, the per-track BVH / TRC and summary.json in out; returns the "
      "summary (summary.json) as a dict. Options as plcr video's (mapping None = none).");
}

}  // namespace
}  // namespace plcr

PYBIND11_MODULE(_plcr, m) {
  m.doc() = "plcr: 3D human skeletons from 2D keypoints (the C++ library's extension; import plcr)";
  plcr::MakeErrorTypes(m);
  py::register_exception_translator(&plcr::TranslateErrors);
  plcr::FindBundledModels();
  plcr::NameOptionsAsInPython();
  plcr::AddModel(m);
  plcr::AddFunctions(m);
  m.attr("NUM_JOINTS") = plcr::kNumJoints;
}
