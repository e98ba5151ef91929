// Slow checks of the whole-scene and large-fit paths (CTest label "slow": run in the normal CI build, left
// out of the sanitizer build, where the first takes about 3 minutes and the second about 3.5, checking
// nothing memory-related that the fast tests of the same code do not).

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmentation_score.hpp"
#include "vhgrasp/perception/segmenter.hpp"

namespace vhgrasp::perception {
namespace {

/// S1 against the labelled mOSD scenes (../shared/data/scenes: 16 of the learn set and test45) with default
/// options: object recall (a cluster with IoU >= 0.5 per object of >= 1000 points) per category. The figures
/// and the command that prints them (tools/eval/mosd_recall.py) are in docs/benchmarks.md; the floors here
/// are the recall measured when the default was chosen, so a regression fails.
TEST(MosdLabelledScenes, DefaultSegmentationRecallsTheObjects) {
  const auto dir = testing::SharedData();
  if (dir.empty()) GTEST_SKIP() << "../shared/data not present: labelled-scene recall test skipped";
  struct Category {
    std::size_t objects = 0;
    std::size_t recalled = 0;
  };
  std::map<std::string, Category> categories;
  std::vector<std::filesystem::path> scenes;
  for (const auto& e : std::filesystem::directory_iterator(dir / "scenes" / "mosd_learn")) {
    if (e.path().extension() == ".pcd") scenes.push_back(e.path());
  }
  scenes.push_back(dir / "scenes" / "mosd_test45.pcd");
  ASSERT_EQ(scenes.size(), 17u);
  Segmenter::Options o;
  o.label_points = true;
  const Segmenter segmenter(o);
  for (const auto& path : scenes) {
    const std::string stem = path.stem().string();
    std::string category = "mixed";
    if (stem.rfind("learn", 0) == 0) {
      const int n = std::stoi(stem.substr(5));
      category = n <= 16 ? "boxes" : n <= 24 ? "stacked" : n <= 32 ? "occluded" : "cylindric";
    }
    const auto input = io::ReadCloud(path);
    ASSERT_EQ(input.labels.size(), static_cast<std::size_t>(input.cloud.size())) << stem;
    const auto score = ScoreSegmentation(input.labels, segmenter.Run(input.cloud).cluster_of_point);
    categories[category].objects += score.objects.size();
    categories[category].recalled += score.Recalled();
  }
  const auto recall = [&](const std::string& c) {
    const Category& k = categories[c];
    return static_cast<double>(k.recalled) / static_cast<double>(std::max<std::size_t>(1, k.objects));
  };
  for (const auto& [name, c] : categories)
    std::cout << name << ": " << c.recalled << " of " << c.objects << "\n";
  EXPECT_EQ(categories["boxes"].objects, 13u);
  EXPECT_GE(recall("boxes"), 13.0 / 13.0);
  EXPECT_GE(recall("cylindric"), 12.0 / 13.0);
  EXPECT_GE(recall("stacked"), 7.0 / 7.0);
  EXPECT_GE(recall("occluded"),
            5.0 / 6.0);  // the target is 75 %; parts on either side of an occluder are joined
  EXPECT_GE(recall("mixed"), 7.0 / 7.0);
}

}  // namespace
}  // namespace vhgrasp::perception

namespace vhgrasp::gpis {
namespace {

TEST(Gpis, AFitJustUnderTheRowLimitIsAccepted) {
  // 990 points with normals on a 5 cm sphere and the 26 outside points: 3986 rows, under the 4000 a fit takes
  // (the refusal above the limit is tested in tests/gpis/gpis_test.cpp).
  Rng rng(3);
  PointCloud cloud;
  cloud.points.resize(3, 990);
  cloud.normals.resize(3, 990);
  for (int i = 0; i < 990; ++i) {
    const Eigen::Vector3d u = rng.UnitVector();
    cloud.points.col(i) = (0.05 * u).cast<float>();
    cloud.normals.col(i) = u.cast<float>();
  }
  const Model m = Gpis().Fit(cloud);
  EXPECT_EQ(m.report().rows, 3986);
  EXPECT_NEAR(m.Mean(Eigen::Vector3d(0.05, 0, 0)), 0.0, 0.01);
}

}  // namespace
}  // namespace vhgrasp::gpis
