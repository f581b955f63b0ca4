// Uses the training component downstream: a synthetic room, a ROC AUC, a logistic fit.
#include <pcl_dgr/synth/scene_generator.h>
#include <pcl_dgr/train/classifier_metrics.h>
#include <pcl_dgr/train/confidence_calibration.h>

#include <cstdio>

int main()
{
  const pcl_dgr::synth::SceneGenerator generator(pcl_dgr::synth::SceneParams{}, 7);
  const pcl_dgr::synth::Scene scene = generator.makeScene(0);
  pcl_dgr::train::ClassifierEvaluation evaluation;
  evaluation.add({0.9f, 0.8f, 0.3f, 0.1f}, {1, 1, 0, 0});
  const double auc = evaluation.evaluate(0.5).auc;
  std::vector<std::array<double, pcl_dgr::core::ConfidenceFeatures::kCount>> x(8);
  std::vector<char> y(8);
  for (int i = 0; i < 8; ++i) {
    x[static_cast<std::size_t>(i)].fill(0.0);
    x[static_cast<std::size_t>(i)][0] = i;
    y[static_cast<std::size_t>(i)] = i >= 4;
  }
  const auto fit = pcl_dgr::train::fitLogistic(x, y, 1.0);
  std::printf("scene with %zu primitives, AUC %.2f, logistic slope %.3f\n", scene.primitives.size(), auc,
              fit.coefficients[0]);
  return scene.primitives.empty() || auc != 1.0 || !(fit.coefficients[0] > 0.0);
}
