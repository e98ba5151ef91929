// An outside program built against the installed vhgrasp: only Eigen and vhgrasp headers are needed.
#include <iostream>
#include <vhgrasp/vhgrasp.hpp>

int main() {
  vhgrasp::sim::PrimitiveScene scene = vhgrasp::sim::PrimitiveScene::TableTop();
  vhgrasp::sim::PrimitiveScene::RenderOptions options;
  options.camera.width = 320;
  options.camera.height = 240;
  options.camera.fx = options.camera.fy = 262.5;
  options.camera.cx = 159.5;
  options.camera.cy = 119.5;
  const auto rendered = scene.Render(options);
  // Euclidean clustering: at 320 × 240 LCCP, the default, splits the 6 × 8 × 12 cm box into patches.
  vhgrasp::perception::Segmenter::Options o;
  o.segmentation = vhgrasp::perception::Segmentation::kEuclidean;
  const auto segmented = vhgrasp::perception::Segmenter(o).Run(rendered.cloud_C);
  std::cout << "consumer: " << segmented.Report() << "\n";
  return segmented.reduced_W.size() == 100 && segmented.clusters.size() == 2 ? 0 : 1;
}
