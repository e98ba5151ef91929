// The Python module `vhgrasp`: the pipeline and its stages on numpy arrays (pybind11).
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "vhgrasp/core/data_files.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/meshing/collision_mesh.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/pipeline/pipeline.hpp"
#include "vhgrasp/pipeline/simulation.hpp"
#include "vhgrasp/quality/grasp_quality.hpp"
#include "vhgrasp/quality/wrench_space.hpp"
#include "vhgrasp/scoring/grasp_network.hpp"
#include "vhgrasp/sim/scene_simulator.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace vhgrasp;

namespace {

using Rows = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// An (N, 3) array (float32 or float64, copied once) as 3 × N floats; rows with a NaN are dropped, as the PCD
/// reader drops them.
Eigen::Matrix3Xf Points(const Rows& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw InvalidArgument(std::string(what) + ": expected an (N, 3) array, found shape (" +
                          std::to_string(a.ndim() > 0 ? a.shape(0) : 0) +
                          (a.ndim() > 1 ? ", " + std::to_string(a.shape(1)) : "") + ")");
  const auto r = a.unchecked<2>();
  std::vector<Eigen::Index> keep;
  for (py::ssize_t i = 0; i < r.shape(0); ++i) {
    if (std::isfinite(r(i, 0)) && std::isfinite(r(i, 1)) && std::isfinite(r(i, 2))) keep.push_back(i);
  }
  Eigen::Matrix3Xf out(3, static_cast<Eigen::Index>(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) {
    for (int c = 0; c < 3; ++c) out(c, static_cast<Eigen::Index>(k)) = static_cast<float>(r(keep[k], c));
  }
  return out;
}

py::array_t<double> Matrix4(const Eigen::Isometry3d& T) {
  py::array_t<double> out({4, 4});
  auto m = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = T.matrix()(r, c);
  }
  return out;
}

py::array_t<double> Array3(const Eigen::Matrix3Xf& p) {
  py::array_t<double> out({static_cast<py::ssize_t>(p.cols()), py::ssize_t{3}});
  auto m = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    for (int c = 0; c < 3; ++c) m(i, c) = p(c, i);
  }
  return out;
}

std::vector<Contact> Contacts(const std::optional<Rows>& a) {
  std::vector<Contact> out;
  if (!a) return out;
  const Eigen::Matrix3Xf p = Points(*a, "contacts");
  for (Eigen::Index i = 0; i < p.cols(); ++i)
    out.push_back(Contact{p.col(i).cast<double>(), std::nullopt, ""});
  return out;
}

py::dict GraspDict(const Grasp& g, const Eigen::Isometry3d& T_CW) {
  py::dict d;
  d["pose_C"] = Matrix4(T_CW * g.pose_W);
  d["pose_W"] = Matrix4(g.pose_W);
  d["score"] = g.score;
  d["quality"] = g.quality;
  d["planner"] = g.planner;
  d["preshape"] = g.preshape;
  d["joints"] = g.joints;
  py::list contacts;
  for (const Contact& c : g.contacts) {
    py::dict cd;
    cd["point_C"] = Eigen::Vector3d(T_CW * c.point);
    if (c.normal) cd["normal_C"] = Eigen::Vector3d(T_CW.linear() * *c.normal);
    cd["link"] = c.link;
    contacts.append(cd);
  }
  d["contacts"] = contacts;
  return d;
}

/// A keyword argument as the text of a command-line value: True/False as on/off, lists comma-joined.
std::string FlagValue(const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "on" : "off";
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string out;
    for (const py::handle& e : v) out += (out.empty() ? "" : ",") + py::str(e).cast<std::string>();
    return out;
  }
  return py::str(v);
}

/// The pipeline's options from keyword arguments named as vhgrasp-plan's flags (without the dashes), parsed
/// by the tools' own option set: the same names, defaults, ranges and messages. Also --touches (touches the
/// pipeline makes through the touch function), --threads, --method, --model.
struct ParsedOptions {
  pipeline::Pipeline::Options pipeline;
  int threads = 0;
  std::string method = "auto";
  std::string model;
};

ParsedOptions ParseOptions(const py::kwargs& kw) {
  ParsedOptions p;
  pipeline::Pipeline::Options& o = p.pipeline;
  CLI::App app{"vhgrasp.Pipeline"};
  const cli::SegmenterOptions s1(app, o.segmenter);
  const auto apply_free_space = cli::AddOneViewOptions(app, o.segmenter);
  cli::AddFreeSpaceTuningOptions(app, o.segmenter, o.exploration.gpis);
  cli::AddSecondLookOptions(app, o);
  const auto apply_planners = cli::AddPlannerOptions(app, o);
  app.add_option("--touches", o.exploration.touches, "touches the pipeline makes")->check(CLI::Range(0, 20));
  app.add_option("--threads", p.threads, "threads")->check(CLI::Range(0, 1024));
  app.add_option("--method", p.method, "S6")->check(CLI::IsMember({"auto", "dnn", "baseline"}));
  app.add_option("--model", p.model, "S6's network");
  std::vector<std::string> args;
  for (const auto& [key, value] : kw)
    args.push_back("--" + py::str(key).cast<std::string>() + "=" + FlagValue(value));
  std::reverse(args.begin(), args.end());  // CLI11 takes the vector reversed
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    const std::size_t dashes = what.find("--");
    if (dashes != std::string::npos && what.find("extra arguments") != std::string::npos)
      what =
          "unknown option '" + what.substr(dashes + 2, what.find_first_of("=]", dashes) - dashes - 2) + "'";
    throw InvalidArgument("Pipeline: " + what + " (options are vhgrasp-plan's flags, e.g. hypotheses=20)");
  }
  s1.Apply();
  apply_free_space();
  apply_planners();
  return p;
}

class PyPipeline {
 public:
  PyPipeline(const std::string& hand, const py::kwargs& kw)
      : hand_file_(HandFile(hand)), hand_(hand::HandModel::Load(hand_file_)), parsed_(ParseOptions(kw)) {
    std::optional<fs::path> model;
    if (!parsed_.model.empty())
      model = parsed_.model;
    else if (parsed_.method != "baseline")
      model = ShippedModelFile(hand_.name());
    if (parsed_.method == "dnn" && !model)
      throw InvalidArgument("method dnn: the hand '" + hand_.name() + "' has no shipped model; give model=");
    if (parsed_.method != "baseline" && model) {
      parsed_.pipeline.method = scoring::Method::kNetwork;
      auto net = std::make_shared<const nn::Network>(nn::Network::Load(*model));
      scoring::CheckGraspNetwork(*net, model->string());
      parsed_.pipeline.model = std::move(net);
    }
    pool_ = std::make_unique<ThreadPool>(parsed_.threads);
    pipeline_ = std::make_unique<pipeline::Pipeline>(hand_, parsed_.pipeline);
  }

  py::dict Plan(const py::object& cloud, const std::optional<Rows>& contacts, std::uint64_t seed,
                const std::optional<py::function>& touch) const {
    PointCloud scene;
    if (py::isinstance<py::str>(cloud) || py::hasattr(cloud, "__fspath__")) {
      const std::string path = py::str(py::module_::import("os").attr("fspath")(cloud));
      scene = io::ReadCloud(path).cloud;
    } else {
      scene.points = Points(cloud.cast<Rows>(), "cloud");
    }
    pipeline::RunArgs args;
    args.contacts_C = Contacts(contacts);
    args.seed = seed;
    args.pool = pool_.get();
    if (touch) {
      args.touch_C = [fn = *touch](const exploration::TouchTarget& t) -> std::optional<Contact> {
        py::gil_scoped_acquire gil;
        const py::object r = fn(t.point, t.approach);
        if (r.is_none()) return std::nullopt;
        const Eigen::Vector3d p = r.cast<Eigen::Vector3d>();
        return Contact{p, std::nullopt, "touch"};
      };
    } else if (parsed_.pipeline.exploration.touches > 0) {
      throw InvalidArgument("plan: touches = " + std::to_string(parsed_.pipeline.exploration.touches) +
                            " but no touch function given (touch=lambda target, approach: point or None)");
    }
    pipeline::PlanResult r;
    {
      py::gil_scoped_release release;
      r = pipeline_->Run(scene, args);
    }
    py::dict out;
    py::list grasps;
    for (const Grasp& g : r.grasps) grasps.append(GraspDict(g, r.scene.T_CW));
    out["grasps"] = grasps;
    out["T_CW"] = Matrix4(r.scene.T_CW);
    out["report"] = r.Report();
    py::dict timings;
    for (const auto& [name, ms] : r.timings.entries()) timings[py::str(name)] = ms;
    out["timings_ms"] = timings;
    out["scorer"] = std::string(scoring::ToString(parsed_.pipeline.method));
    return out;
  }
  const hand::HandModel& hand() const { return hand_; }
  const pipeline::Pipeline& pipeline() const { return *pipeline_; }
  const ThreadPool* pool() const { return pool_.get(); }

 private:
  fs::path hand_file_;
  hand::HandModel hand_;
  ParsedOptions parsed_;
  std::unique_ptr<ThreadPool> pool_;
  std::unique_ptr<pipeline::Pipeline> pipeline_;
};

/// A simulated scene of a mesh (vhgrasp-sim's): the cloud in C, the touches the pipeline made, the truth.
py::dict SimulateScene(const std::string& mesh_path, std::uint64_t seed, int touches, double scale,
                       const std::string& hand) {
  py::kwargs kw;
  kw["touches"] = touches;
  kw["method"] = "baseline";
  const PyPipeline pipe(hand, kw);
  sim::ObjectLibrary::Options lo;
  lo.scale = scale;
  pipeline::SimulatedPerception p;
  {
    py::gil_scoped_release release;
    const sim::SimObject object = sim::ObjectLibrary(lo).Load(mesh_path);
    pipeline::SimulationOptions so;
    so.error_samples = 0;
    pipeline::RunArgs args;
    args.pool = pipe.pool();
    p = pipeline::PerceiveSimulatedScene(pipe.pipeline(), sim::SceneSimulator(), object, seed, so, args);
  }
  py::dict out;
  out["cloud"] = Array3(p.scene.frame.cloud_C.points);
  Eigen::Matrix3Xf contacts(3, static_cast<Eigen::Index>(p.contacts_C.size()));
  for (std::size_t i = 0; i < p.contacts_C.size(); ++i)
    contacts.col(static_cast<Eigen::Index>(i)) = p.contacts_C[i].point.cast<float>();
  out["contacts"] = Array3(contacts);
  py::dict truth;
  truth["vertices_C"] = Array3(p.scene.truth_C.vertices);
  py::array_t<int> faces({static_cast<py::ssize_t>(p.scene.truth_C.num_faces()), py::ssize_t{3}});
  auto f = faces.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < p.scene.truth_C.num_faces(); ++i) {
    for (int c = 0; c < 3; ++c) f(i, c) = p.scene.truth_C.faces(c, i);
  }
  truth["faces"] = faces;
  truth["table_C"] = Eigen::Vector4d(p.scene.table_C);
  truth["T_C_object"] = Matrix4(p.scene.T_C_object());
  out["truth"] = truth;
  return out;
}

py::dict Segment(const Rows& cloud) {
  PointCloud scene;
  scene.points = Points(cloud, "cloud");
  perception::SegmentedScene s;
  {
    py::gil_scoped_release release;
    s = perception::Segmenter().Run(scene);
  }
  py::dict out;
  const Eigen::Isometry3f T = s.T_CW.cast<float>();
  out["object_C"] = Array3((T * s.object_W.points.colwise().homogeneous()).topRows<3>());
  out["normals_C"] = Array3(T.linear() * s.object_W.normals);
  out["object_W"] = Array3(s.object_W.points);
  out["plane_C"] = s.plane_C;
  out["T_CW"] = Matrix4(s.T_CW);
  py::list clusters;
  for (const auto& c : s.clusters) clusters.append(py::dict(py::arg("points") = c.points));
  out["clusters"] = clusters;
  return out;
}

class PyModel {
 public:
  explicit PyModel(gpis::Model m) : model(std::move(m)) {}
  py::tuple Predict(const Rows& xyz) const {
    const Eigen::Matrix3Xf p = Points(xyz, "xyz");
    const Eigen::Index n = p.cols();
    py::array_t<double> mean(n), variance(n), gradient({n, Eigen::Index{3}});
    auto m = mean.mutable_unchecked<1>();
    auto v = variance.mutable_unchecked<1>();
    auto g = gradient.mutable_unchecked<2>();
    for (Eigen::Index i = 0; i < n; ++i) {
      const gpis::Prediction q = model.Predict(p.col(i).cast<double>());
      m(i) = q.mean;
      v(i) = q.variance;
      for (int c = 0; c < 3; ++c) g(i, c) = q.gradient(c);
    }
    return py::make_tuple(mean, variance, gradient);
  }
  gpis::Model model;
};

PyModel FitGpis(const Rows& points, const std::optional<Rows>& normals, const std::optional<Rows>& touches) {
  PointCloud cloud;
  cloud.points = Points(points, "points");
  if (normals) {
    cloud.normals = Points(*normals, "normals");
    if (cloud.normals.cols() != cloud.points.cols())
      throw InvalidArgument("normals: " + std::to_string(cloud.normals.cols()) + " rows for " +
                            std::to_string(cloud.points.cols()) + " points");
  }
  const std::vector<Contact> contacts = Contacts(touches);
  py::gil_scoped_release release;
  return PyModel(gpis::Gpis().Fit(cloud, contacts));
}

py::tuple Mesh(const PyModel& m, double resolution_m) {
  meshing::MarchingCubes::Options o;
  o.resolution_m = resolution_m;
  TriangleMesh mesh;
  {
    py::gil_scoped_release release;
    mesh = meshing::MarchingCubes(o).Run(m.model).mesh;
  }
  py::array_t<int> faces({static_cast<py::ssize_t>(mesh.num_faces()), py::ssize_t{3}});
  auto f = faces.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < mesh.num_faces(); ++i) {
    for (int c = 0; c < 3; ++c) f(i, c) = mesh.faces(c, i);
  }
  return py::make_tuple(Array3(mesh.vertices), faces);
}

py::list Evaluate(const Rows& vertices,
                  const py::array_t<int, py::array::c_style | py::array::forcecast>& faces,
                  const std::vector<Eigen::Matrix4d>& grasps, const std::string& hand_name,
                  const std::optional<Eigen::Vector4d>& table, int perturbations, std::uint64_t seed,
                  const std::string& preshape) {
  const hand::HandModel hand = hand::HandModel::Load(HandFile(hand_name));
  TriangleMesh mesh;
  mesh.vertices = Points(vertices, "vertices");
  if (faces.ndim() != 2 || faces.shape(1) != 3) throw InvalidArgument("faces: expected an (M, 3) int array");
  mesh.faces.resize(3, faces.shape(0));
  const auto fr = faces.unchecked<2>();
  for (py::ssize_t i = 0; i < fr.shape(0); ++i) {
    for (int c = 0; c < 3; ++c) {
      if (fr(i, c) < 0 || fr(i, c) >= mesh.vertices.cols())
        throw InvalidArgument("faces: row " + std::to_string(i) + " names a vertex outside [0, " +
                              std::to_string(mesh.vertices.cols()) + ")");
      mesh.faces(c, i) = fr(i, c);
    }
  }
  std::vector<quality::GraspQuality> q(grasps.size());
  {
    py::gil_scoped_release release;
    const meshing::CollisionMesh collision(mesh);
    const Eigen::Vector3d centre = meshing::VolumeCentroid(mesh);
    const double lambda = quality::TorqueScale(mesh, centre);
    quality::GraspEvaluator::Options o;
    o.perturbations = perturbations;
    o.seed = seed;
    o.preshape = preshape;
    const quality::GraspEvaluator evaluator(hand, collision, centre, lambda, o);
    for (std::size_t i = 0; i < grasps.size(); ++i)
      q[i] = evaluator.Evaluate(Eigen::Isometry3d(grasps[i]), table);
  }
  py::list out;
  for (const auto& g : q) {
    out.append(py::dict(py::arg("p_g") = g.p_g, py::arg("force_closure") = g.force_closure,
                        py::arg("epsilon") = g.epsilon, py::arg("contacts") = g.closing.contacts.size()));
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(vhgrasp, m) {
  m.doc() = "vhgrasp: visuo-haptic grasping of unknown objects (Ottenhaus et al. 2019) on numpy arrays";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const NotFoundError& e) {
      PyErr_SetString(PyExc_LookupError, e.what());
    } catch (const Error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  py::class_<hand::HandModel>(m, "HandModel")
      .def_static(
          "load", [](const std::string& name) { return hand::HandModel::Load(HandFile(name)); },
          py::arg("name_or_path"),
          "A shipped hand by name (armar6, parallel_jaw, parallel_jaw_wide) or a hand file.")
      .def_property_readonly("name", &hand::HandModel::name)
      .def_property_readonly("aperture_m", &hand::HandModel::aperture_m);

  py::class_<PyPipeline>(m, "Pipeline")
      .def(
          py::init<const std::string&, const py::kwargs&>(), py::arg("hand") = "armar6",
          "S1-S7 with the tools' defaults; options by the tools' flag names: hypotheses, touches, "
          "free_space, "
          "symmetry, max_closings, planning_max_faces, resolution_m, reach_cone_deg, threads (0: every CPU).")
      .def(
          "plan", &PyPipeline::Plan, py::arg("cloud"), py::arg("contacts") = py::none(), py::arg("seed") = 1,
          py::arg("touch") = py::none(),
          "Plans on an (N, 3) array in the camera frame C (or a .pcd / .ply path). contacts: (K, 3) touches "
          "made before, in C. touch: a function (target, approach) -> point or None, called for each touch "
          "the pipeline makes. Returns grasps (best first: pose_C, pose_W, score, planner, preshape, joints, "
          "contacts), T_CW, report, timings_ms, scorer.")
      .def_property_readonly("hand", &PyPipeline::hand, py::return_value_policy::reference_internal);

  m.def(
      "read_cloud",
      [](const std::string& path) {
        const Eigen::Matrix3Xf p = io::ReadCloud(path).cloud.points;
        py::array_t<float> out({static_cast<py::ssize_t>(p.cols()), py::ssize_t{3}});
        auto m = out.mutable_unchecked<2>();
        for (Eigen::Index i = 0; i < p.cols(); ++i) {
          for (int c = 0; c < 3; ++c) m(i, c) = p(c, i);
        }
        return out;
      },
      py::arg("path"),
      "A .pcd or .ply cloud's points as an (N, 3) float32 array (non-finite points dropped).");
  m.def("simulate_scene", &SimulateScene, py::arg("mesh"), py::arg("seed") = 1, py::arg("touches") = 0,
        py::arg("scale") = 0.0, py::arg("hand") = "armar6",
        "vhgrasp-sim's scene of a mesh file: the object dropped on a table and rendered (cloud in C), the "
        "touches the pipeline makes on its true surface (contacts in C), and the truth (vertices_C, faces, "
        "table_C, T_C_object). scale: factor to metres (0: the mesh is in metres).");
  m.def(
      "segment", &Segment, py::arg("cloud"),
      "S1 on an (N, 3) array in C: the object's points (C and W) and outward normals, the table plane, T_CW, "
      "the clusters.");

  py::class_<PyModel>(m, "GpisModel")
      .def("predict", &PyModel::Predict, py::arg("xyz"), "(mean, variance, gradient) at (N, 3) points.");
  m.def("fit_gpis", &FitGpis, py::arg("points"), py::arg("normals") = py::none(),
        py::arg("touches") = py::none(),
        "S3: a GPIS fitted to surface points (with outward normals when given) and touches.");
  m.def("mesh", &Mesh, py::arg("model"), py::arg("resolution_m") = 0.005,
        "S4's marching cubes of a GPIS: (vertices (V, 3), faces (F, 3)).");
  m.def(
      "evaluate", &Evaluate, py::arg("vertices"), py::arg("faces"), py::arg("grasps"),
      py::arg("hand") = "armar6", py::arg("table") = py::none(), py::arg("perturbations") = 30,
      py::arg("seed") = 1, py::arg("preshape") = "open",
      "The ground truth of grasps (4x4 TCP poses in the mesh's frame) on a mesh: p_g, force_closure, epsilon "
      "per grasp. table: (nx, ny, nz, d) in the mesh's frame.");
}
