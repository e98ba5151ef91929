#include "vhgrasp/io/grasps_io.hpp"
#include "io/json_read.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/atomic_write.hpp"

namespace vhgrasp::io {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

json Load(const fs::path& path) {
  const std::string text = detail::ReadInputFile(path, 256u << 20, "JSON file");
  if (text.empty()) throw FormatError(path, "", "file is empty");
  try {
    return detail::ParseBounded(text);
  } catch (const detail::JsonTooDeep& e) {
    throw FormatError(path, "", std::string("not valid JSON: ") + e.what());
  } catch (const json::parse_error& e) {
    throw FormatError(path, "byte " + std::to_string(e.byte), std::string("not valid JSON: ") + e.what());
  } catch (const json::exception& e) {  // a number too large for a double is out_of_range, not parse_error
    throw FormatError(path, "", std::string("not valid JSON: ") + e.what());
  }
}

/// A 4×4 array of rows holding a rigid transform (orthonormal rotation, last row 0 0 0 1).
Eigen::Isometry3d Transform(const fs::path& path, const json& j, const std::string& where) {
  Eigen::Matrix4d m;
  if (!j.is_array() || j.size() != 4) throw FormatError(path, where, "expected a 4×4 array of rows");
  for (int r = 0; r < 4; ++r) {
    if (!j[r].is_array() || j[r].size() != 4) throw FormatError(path, where, "expected a 4×4 array of rows");
    for (int c = 0; c < 4; ++c) {
      if (!j[r][c].is_number())
        throw FormatError(path, where, "expected numbers, found " + detail::Brief(j[r][c]));
      m(r, c) = j[r][c].get<double>();
    }
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || !(R.transpose() * R).isIdentity(1e-6) || R.determinant() < 0 ||
      !m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9)) {
    throw FormatError(path, where, "expected a rigid transform (orthonormal rotation, last row 0 0 0 1)");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

}  // namespace

GraspsFile ReadGrasps(const fs::path& path) {
  const json doc = Load(path);
  if (!doc.is_object()) throw FormatError(path, "", "expected a JSON object");
  // A later version may change what a pose means (frame, units): read only the one this code knows.
  if (!doc.contains("format")) throw FormatError(path, "format", "missing: expected \"vhgrasp.grasps/1\"");
  if (doc["format"] != "vhgrasp.grasps/1")
    throw FormatError(path, "format", "expected \"vhgrasp.grasps/1\", found " + detail::Brief(doc["format"]));
  GraspsFile file;
  if (!doc.contains("frame") || !doc["frame"].is_string()) {
    throw FormatError(path, "frame", "missing: expected \"C\", \"W\" or \"object\"");
  }
  file.frame = doc["frame"].get<std::string>();
  if (file.frame != "C" && file.frame != "W" && file.frame != "object") {
    throw FormatError(path, "frame", "expected \"C\", \"W\" or \"object\", found \"" + file.frame + "\"");
  }
  if (doc.contains("hand") && doc["hand"].is_string()) file.hand = doc["hand"].get<std::string>();
  if (doc.contains("T_CW")) file.T_CW = Transform(path, doc["T_CW"], "T_CW");
  if (!doc.contains("grasps") || !doc["grasps"].is_array()) {
    throw FormatError(path, "grasps", "missing: expected an array of grasps");
  }
  const json& grasps = doc["grasps"];
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const std::string where = "grasps[" + std::to_string(i) + "]";
    if (!grasps[i].is_object() || !grasps[i].contains("pose"))
      throw FormatError(path, where + ".pose", "missing");
    file.poses.push_back(Transform(path, grasps[i]["pose"], where + ".pose"));
    std::string preshape = "open";
    if (grasps[i].contains("preshape")) {
      if (!grasps[i]["preshape"].is_string() || grasps[i]["preshape"].get<std::string>().empty())
        throw FormatError(path, where + ".preshape",
                          "expected a preshape name, found " + detail::Brief(grasps[i]["preshape"]));
      preshape = grasps[i]["preshape"].get<std::string>();
    }
    file.preshapes.push_back(preshape);
  }
  return file;
}

Truth ReadTruth(const fs::path& path) {
  const json doc = Load(path);
  // Compared as JSON: value("format", "") threw nlohmann's type_error for a format that is not a string
  // (found by tools/fuzz.sh: {"format": [[1, 0, 0, 0.1], ...]}).
  if (!doc.is_object() || !doc.contains("format") || doc["format"] != "vhgrasp.truth/1") {
    throw FormatError(
        path, "format",
        "expected \"vhgrasp.truth/1\", found " +
            (doc.is_object() && doc.contains("format") ? detail::Brief(doc["format"]) : std::string("none")));
  }
  Truth truth;
  if (!doc.contains("mesh") || !doc["mesh"].is_string())
    throw FormatError(path, "mesh", "missing: expected a path");
  truth.mesh = doc["mesh"].get<std::string>();
  if (truth.mesh.is_relative()) truth.mesh = path.parent_path() / truth.mesh;
  if (doc.contains("scale")) {
    if (!doc["scale"].is_number() || !(doc["scale"].get<double>() > 0.0) ||
        !(doc["scale"].get<double>() <= 1000.0)) {
      throw FormatError(path, "scale",
                        "expected a factor to metres in (0, 1000], found " + detail::Brief(doc["scale"]));
    }
    truth.scale = doc["scale"].get<double>();
  }
  if (!doc.contains("T_C_object")) throw FormatError(path, "T_C_object", "missing");
  truth.T_C_object = Transform(path, doc["T_C_object"], "T_C_object");
  if (doc.contains("table_C")) {
    const json& t = doc["table_C"];
    const auto number = [](const json& v) { return v.is_number() && std::isfinite(v.get<double>()); };
    if (!t.is_array() || t.size() != 4 || !std::all_of(t.begin(), t.end(), number)) {
      throw FormatError(path, "table_C", "expected 4 numbers (nx, ny, nz, d), found " + detail::Brief(t));
    }
    const Eigen::Vector4d plane(t[0].get<double>(), t[1].get<double>(), t[2].get<double>(),
                                t[3].get<double>());
    if (std::abs(plane.head<3>().norm() - 1.0) > 1e-3) {
      throw FormatError(
          path, "table_C",
          "expected a unit normal (nx, ny, nz), found one of length " + FormatValue(plane.head<3>().norm()));
    }
    truth.table_C = plane;
  }
  return truth;
}

namespace {

using ojson = nlohmann::ordered_json;

ojson Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

ojson Rows(const Eigen::Isometry3d& T) {
  ojson rows = ojson::array();
  const Eigen::Matrix4d m = T.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

/// One grasp with its pose, approach and contacts mapped by T (W → the output frame).
ojson GraspJson(const Grasp& g, int rank, const Eigen::Isometry3d& T, const std::string& scorer) {
  const Eigen::Isometry3d pose = T * g.pose_W;
  const Eigen::Quaterniond q(pose.linear());
  ojson j;
  j["rank"] = rank;
  j["score"] = g.score;
  if (!scorer.empty()) {
    j["baseline_score"] = g.quality;
    j["network_p_g"] = scorer == "dnn" ? ojson(g.score) : ojson(nullptr);
  }
  j["planner"] = g.planner;
  j["preshape"] = g.preshape;
  j["quality"] = g.quality;
  j["pose"] = Rows(pose);
  j["position"] = Vec(pose.translation());
  j["quaternion_wxyz"] = {q.w(), q.x(), q.y(), q.z()};
  j["approach"] = Vec(pose.linear().col(2));
  j["joints"] = ojson::object();
  for (const auto& [name, value] : g.joints) j["joints"][name] = value;
  j["contacts"] = ojson::array();
  for (const Contact& c : g.contacts) {
    ojson cj;
    cj["point"] = Vec(T * c.point);
    if (c.normal) cj["normal"] = Vec(T.linear() * *c.normal);
    cj["link"] = c.link;
    j["contacts"].push_back(cj);
  }
  return j;
}

}  // namespace

std::string FormatGrasps(const GraspsDocument& d) {
  ojson j;
  j["format"] = "vhgrasp.grasps/1";
  j["frame"] = "C";
  j["hand"] = d.hand;
  if (!d.scorer.empty()) j["scorer"] = d.scorer;
  j["T_CW"] = Rows(d.T_CW);
  j["grasps"] = ojson::array();
  j["grasps_W"] = ojson::array();
  for (std::size_t i = 0; i < d.grasps_W.size(); ++i) {
    const int rank = static_cast<int>(i) + 1;
    j["grasps"].push_back(GraspJson(d.grasps_W[i], rank, d.T_CW, d.scorer));
    j["grasps_W"].push_back(GraspJson(d.grasps_W[i], rank, Eigen::Isometry3d::Identity(), d.scorer));
  }
  j["timings_ms"] = ojson::object();
  for (const auto& [name, ms] : d.timings.entries()) j["timings_ms"][name] = ms;
  j["report"] = d.report;
  return j.dump(2) + "\n";
}

void WriteGrasps(const std::filesystem::path& path, const GraspsDocument& document) {
  const std::string text = FormatGrasps(document);
  WriteBytesAtomically(path, text);
}

void WriteTruth(const std::filesystem::path& path, const Truth& truth) {
  const fs::path folder = fs::absolute(path).parent_path();
  const fs::path mesh = fs::absolute(truth.mesh).lexically_normal();
  const fs::path relative = mesh.lexically_relative(folder);
  ojson doc;
  doc["format"] = "vhgrasp.truth/1";
  doc["mesh"] = (relative.empty() ? mesh : relative).generic_string();
  doc["scale"] = truth.scale;
  doc["T_C_object"] = Rows(truth.T_C_object);
  if (truth.table_C) {
    const Eigen::Vector4d& t = *truth.table_C;
    doc["table_C"] = {t(0), t(1), t(2), t(3)};
  }
  const std::string text = doc.dump(2) + "\n";
  WriteBytesAtomically(path, text);
}

}  // namespace vhgrasp::io
