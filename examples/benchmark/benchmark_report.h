#pragma once
// Results of the benchmark: one row per (problem, method), aggregated per method into the
// paper's metrics, written as Markdown and CSV.
#include "benchmark/benchmark_methods.h"

#include <pcl_dgr/evaluation/pose_error.h>

#include <ostream>
#include <string>
#include <vector>

namespace pcl_dgr_bench {

/// Success thresholds (3DMatch: 15 deg / 0.3 m; KITTI: 5 deg / 0.6 m).
struct SuccessCriteria {
  double max_rotation_deg = 15.0;
  double max_translation_m = 0.3;
  /// When > 0, TE below this many working voxels of the problem replaces max_translation_m: the
  /// 3DMatch rule (0.3 m = 6 voxels of 5 cm) carried to data of any scale.
  double max_translation_voxels = 0.0;

  double maxTranslation(double voxel_size) const
  {
    return max_translation_voxels > 0.0 ? max_translation_voxels * voxel_size : max_translation_m;
  }
  bool success(double re_deg, double te_m, double voxel_size) const
  {
    return pcl_dgr::evaluation::SuccessRule{max_rotation_deg, maxTranslation(voxel_size)}.accepts({re_deg, te_m});
  }
};

struct ResultRow {
  std::string pair;
  int rotation = -1;
  double overlap = -1.0;
  double voxel_size = 0.0;
  std::string method;
  bool converged = false;
  bool success = false;
  std::string path;
  bool unguided = false;      ///< DGR's safeguard ran without the network's weights
  double voxels_across = 0.0; ///< DGR: the smaller cloud's size in voxels (0: not measured)
  double re_deg = 0.0, te_m = 0.0;
  double seconds = 0.0;         ///< the method alone
  double feature_seconds = 0.0; ///< FPFH of both clouds (shared by all methods)
  std::size_t source_points = 0, target_points = 0;
  pcl_dgr::core::StageTimings timings;
  std::vector<float> scores; ///< the network's phi(w) per correspondence (DGR with a model)
  std::vector<char> labels;  ///< ground-truth inlier label per correspondence
  int correspondences = -1, gt_inliers = -1, pose_inliers = -1; ///< see MethodOutput
  double confidence = -1.0; ///< DGR's confidence in its pose (-1: the method has none)
  pcl_dgr::core::ConfidenceFeatures confidence_features;
};

/// The inlier network as a classifier: precision and recall at a threshold, area under the ROC.
struct ClassifierSummary {
  int problems = 0;                     ///< problems with scores
  double inlier_ratio = 0.0;            ///< of the putative correspondences, pooled
  double precision = 0.0, recall = 0.0; ///< pooled over all correspondences, at `threshold`
  double threshold = 0.5;
  double pooled_auc = 0.0; ///< ROC AUC of all correspondences together
  double mean_auc = 0.0;   ///< mean of the per-problem AUCs
};

/// Per-method aggregate in the paper's protocol: recall over all problems, TE and RE averaged over
/// successful ones, times over all.
struct MethodSummary {
  std::string method;
  std::string settings;
  int problems = 0, successes = 0, dgr_path = 0, safeguard_path = 0;
  int unguided_safeguard = 0;                    ///< safeguard poses found without the network's weights
  int converged = 0;                             ///< problems the method reported as converged
  int correct_not_converged = 0;                 ///< right poses the method did not trust
  int wrong_converged = 0;                       ///< wrong poses reported as converged (the worst outcome)
  double recall = 0.0;                           ///< right poses / problems, whatever the method said
  double precision_converged = 0.0;              ///< right poses among the converged ones
  double recall_converged = 0.0;                 ///< right and converged / problems
  double mean_te_m = 0.0, mean_re_deg = 0.0;     ///< over successes
  double median_te_m = 0.0, median_re_deg = 0.0; ///< over all problems
  double median_seconds = 0.0, mean_seconds = 0.0;
  double median_total_seconds = 0.0; ///< including the features of both clouds
  pcl_dgr::core::StageTimings median_stage_seconds;
  ClassifierSummary classifier;
};

std::vector<MethodSummary> summarise(const std::vector<ResultRow>& rows, const std::vector<std::string>& methods,
                                     const std::vector<std::string>& settings);

void writeMarkdown(std::ostream& out, const std::vector<MethodSummary>& summaries, const SuccessCriteria& criteria,
                   const std::string& header);
void writeCsv(std::ostream& out, const std::vector<ResultRow>& rows);

/// Fits DGRParameters::confidence.model to the rows of `method` (label: success) by L2-regularised
/// logistic regression and writes the C++ initialiser and the fit's statistics to `out`. The inputs
/// of the out-of-domain model alone (voxels_across, unweighted) are held constant, so they get 0.
pcl_dgr::core::ConfidenceModel fitConfidence(const std::vector<ResultRow>& rows, const std::string& method,
                                             std::ostream& out);

/// A one-line description of the machine (CPU model, cores), for the report.
std::string machineDescription();

} // namespace pcl_dgr_bench
