// Plans grasps for the object on the table in a scene cloud, with one touch from a robot's driver.
#include <iostream>
#include <optional>
#include <vhgrasp/vhgrasp.hpp>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: plan_grasps SCENE.pcd HAND.json\n";
    return 1;
  }
  const auto input = vhgrasp::io::ReadCloud(argv[1]);
  const auto hand = vhgrasp::hand::HandModel::Load(argv[2]);
  vhgrasp::pipeline::Pipeline::Options options;  // the tools' defaults; S6 = the baseline without a model
  options.exploration.touches = 1;
  vhgrasp::pipeline::RunArgs args;
  args.touch_C = [](const vhgrasp::exploration::TouchTarget& t) -> std::optional<vhgrasp::Contact> {
    // A robot moves a fingertip to t.point along t.approach (frame C) and reports where it touched.
    (void)t;
    return std::nullopt;  // a miss
  };
  const vhgrasp::ThreadPool pool(0);  // every CPU this process may use
  args.pool = &pool;
  const vhgrasp::pipeline::PlanResult r = vhgrasp::pipeline::Pipeline(hand, options).Run(input.cloud, args);
  for (const vhgrasp::Grasp& g : r.grasps) {  // best first, in W; r.scene.T_CW maps them to C
    const Eigen::Isometry3d pose_C = r.scene.T_CW * g.pose_W;
    std::cout << g.planner << " " << g.preshape << " score " << g.score << " at "
              << pose_C.translation().transpose() << "\n";
  }
  return r.grasps.empty() ? 4 : 0;
}
