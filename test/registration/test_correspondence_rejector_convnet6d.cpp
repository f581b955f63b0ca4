// CorrespondenceRejectorConvNet6D with the shipped model: in a plain PCL pipeline on a real
// redkitchen pair (a room the model never saw), and its errors on bad model files.
#include "registration_test_utils.h"

#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/registration/correspondence_rejection_convnet6d.h>
#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/weighted_procrustes_estimation.h>
#include <pcl_dgr/sparse/model_file.h>
#include <pcl_dgr/train/classifier_metrics.h>

#include <pcl/registration/transformation_estimation_svd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <numeric>

using namespace pcl_dgr_test;
using Rejector = pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointXYZ>;

namespace {

struct LabelledMatches {
  pcl::PointCloud<pcl::PointXYZ>::Ptr source, target;
  pcl::Correspondences correspondences;
  std::vector<char> inlier; // ||T x - y|| < 4 v, the training label
  Eigen::Matrix4d truth;
};

LabelledMatches redkitchenMatches(std::size_t pair_index, std::uint64_t rotation_seed)
{
  const double voxel = 0.05;
  const auto pairs = pairList("3dmatch/pairs.txt");
  REQUIRE(pairs.size() > pair_index);
  const auto& pair = pairs[pair_index];
  const PreparedCloud& src = prepared(pair.source_path, voxel);
  const PreparedCloud& tgt = prepared(pair.target_path, voxel);
  const Eigen::Matrix4d M = randomMotion(rotation_seed);
  LabelledMatches out;
  out.source = moved(*src.voxels, M);
  out.target = tgt.voxels;
  out.truth = pair.ground_truth * M.inverse();
  const auto matches = pcl_dgr::frontend::matchFeatures(pcl_dgr::frontend::toFeatureMatrix(*src.features),
                                                        pcl_dgr::frontend::toFeatureMatrix(*tgt.features));
  const Eigen::Matrix3d R = out.truth.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = out.truth.topRightCorner<3, 1>();
  for (std::size_t i = 0; i < matches.size(); ++i) {
    out.correspondences.emplace_back(matches.source[i], matches.target[i], matches.squared_distance[i]);
    const Eigen::Vector3d x = (*out.source)[matches.source[i]].getVector3fMap().cast<double>();
    const Eigen::Vector3d y = (*out.target)[matches.target[i]].getVector3fMap().cast<double>();
    out.inlier.push_back((R * x + t - y).norm() < 4 * voxel);
  }
  return out;
}

std::string writeTemporary(const std::string& name, const std::string& bytes)
{
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path.string();
}

} // namespace

TEST_CASE("this build ships a trained inlier model", "[convnet6d]")
{
  REQUIRE(pcl_dgr::hasDefaultInlierNetwork());
  const auto network = pcl_dgr::defaultInlierNetwork();
  REQUIRE(network);
  CHECK(network->metadata().voxel_size == Approx(0.05));
  CHECK(pcl_dgr::defaultWeighting() != nullptr);
  Rejector rejector;
  CHECK(rejector.getVoxelSize() == Approx(0.05));
  CHECK(rejector.getClassName() == "CorrespondenceRejectorConvNet6D");
}

TEST_CASE("the shipped model separates inliers from outliers on an unseen real room", "[convnet6d][3dmatch]")
{
  // Pooled over the nine redkitchen pairs, each under a random rotation: single pairs vary too much
  // (3DLoMatch pairs keep a handful of correspondences) for a per-pair bound to mean anything.
  std::vector<double> aucs, re_net, re_uniform;
  std::size_t total = 0, total_inliers = 0, kept_total = 0, kept_inliers = 0;
  for (std::size_t pair_index = 0; pair_index < 9; ++pair_index) {
    const LabelledMatches m = redkitchenMatches(pair_index, 5 + pair_index);
    Rejector rejector;
    rejector.setInputSource(m.source);
    rejector.setInputTarget(m.target);
    rejector.setInputCorrespondences(pcl::make_shared<pcl::Correspondences>(m.correspondences));
    pcl::Correspondences kept;
    rejector.getCorrespondences(kept);
    const auto& w = rejector.getWeights();
    REQUIRE(w.size() == m.correspondences.size());

    const auto& kept_w = rejector.getRemainingWeights();
    REQUIRE(kept_w.size() == kept.size());
    std::size_t next = 0; // kept is an ordered subsequence of the input
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const auto& c = kept[k];
      REQUIRE(kept_w[k] >= rejector.getInlierThreshold());
      while (next < m.correspondences.size() && (m.correspondences[next].index_query != c.index_query ||
                                                 m.correspondences[next].index_match != c.index_match))
        ++next;
      REQUIRE(next < m.correspondences.size());
      REQUIRE(w[next] == kept_w[k]);
      // PCL's meaning of `distance` is kept for the next rejector of a chain.
      REQUIRE(c.distance == m.correspondences[next].distance);
      kept_inliers += m.inlier[next++];
    }
    kept_total += kept.size();
    total += m.inlier.size();
    total_inliers += static_cast<std::size_t>(std::count(m.inlier.begin(), m.inlier.end(), 1));
    pcl_dgr::train::ClassifierEvaluation evaluation;
    evaluation.add(std::vector<float>(w.begin(), w.end()), m.inlier);
    aucs.push_back(evaluation.evaluate(0.5).auc);

    // The weights as a PCL pipeline would use them: Weighted Procrustes on the kept correspondences
    // and their probabilities, against plain SVD on all putative correspondences.
    pcl::registration::WeightedProcrustesEstimation<pcl::PointXYZ, pcl::PointXYZ> procrustes;
    procrustes.setWeights(kept_w);
    pcl::registration::TransformationEstimationSVD<pcl::PointXYZ, pcl::PointXYZ> svd;
    Eigen::Matrix4f T_net = Eigen::Matrix4f::Identity(), T_uniform;
    if (kept.size() >= 3)
      procrustes.estimateRigidTransformation(*m.source, *m.target, kept, T_net);
    svd.estimateRigidTransformation(*m.source, *m.target, m.correspondences, T_uniform);
    re_net.push_back(rotationErrorDeg(T_net.cast<double>(), m.truth));
    re_uniform.push_back(rotationErrorDeg(T_uniform.cast<double>(), m.truth));
  }
  const double base_rate = static_cast<double>(total_inliers) / static_cast<double>(total);
  const double precision =
      static_cast<double>(kept_inliers) / static_cast<double>(std::max<std::size_t>(kept_total, 1));
  const double recall = static_cast<double>(kept_inliers) / static_cast<double>(total_inliers);
  const double mean_auc = std::accumulate(aucs.begin(), aucs.end(), 0.0) / static_cast<double>(aucs.size());
  std::sort(re_net.begin(), re_net.end());
  std::sort(re_uniform.begin(), re_uniform.end());
  INFO("inlier ratio " << base_rate << ", mean AUC " << mean_auc << ", precision " << precision << ", recall " << recall
                       << ", median rotation error " << re_net[4] << " deg (network) vs " << re_uniform[4]
                       << " deg (all, SVD)");
  CHECK(mean_auc > 0.75);
  CHECK(precision > 2.0 * base_rate);
  CHECK(recall > 0.2);
  CHECK(re_net[4] < 0.5 * re_uniform[4]);
  CHECK(re_net[4] < 10.0);
}

TEST_CASE("rejector input errors are reported, never a wrong answer", "[convnet6d]")
{
  Rejector rejector;
  pcl::Correspondences kept{pcl::Correspondence(0, 0, 1.0f)};
  SECTION("empty input gives empty output")
  {
    rejector.getRemainingCorrespondences({}, kept);
    CHECK(kept.empty());
    CHECK(rejector.getWeights().empty());
  }
  SECTION("no clouds set gives nothing")
  {
    rejector.getRemainingCorrespondences({pcl::Correspondence(0, 0, 1.0f)}, kept);
    CHECK(kept.empty());
  }
  SECTION("out-of-range and non-finite correspondences give nothing")
  {
    auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    cloud->push_back({0.f, 0.f, 0.f});
    cloud->push_back({std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f});
    rejector.setInputSource(cloud);
    rejector.setInputTarget(cloud);
    rejector.getRemainingCorrespondences({pcl::Correspondence(0, 7, 1.0f)}, kept);
    CHECK(kept.empty());
    rejector.getRemainingCorrespondences({pcl::Correspondence(1, 0, 1.0f)}, kept);
    CHECK(kept.empty());
  }
}

TEST_CASE("bad model files are refused with the reason", "[convnet6d]")
{
  CHECK_THROWS_AS(Rejector("/nonexistent/model.pdgr"), pcl_dgr::sparse::ModelFileError);
  CHECK_THROWS_AS(Rejector(writeTemporary("pcl_dgr_not_a_model.pdgr", "hello, I am not a model")),
                  pcl_dgr::sparse::ModelFileError);

  // A real model, cut short.
  const auto network = pcl_dgr::defaultInlierNetwork();
  const auto full = std::filesystem::temp_directory_path() / "pcl_dgr_full_model.pdgr";
  pcl_dgr::sparse::ModelFile::save(full.string(), network->network(), network->metadata());
  std::ifstream in(full, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() > 1000);
  const std::string truncated = writeTemporary("pcl_dgr_truncated_model.pdgr", bytes.substr(0, bytes.size() / 2));
  try {
    Rejector r(truncated);
    FAIL("a truncated model loaded");
  } catch (const pcl_dgr::sparse::ModelFileError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).size() > 10);
  }
  Rejector ok(full.string());
  CHECK(ok.getNetwork()->network().parameterCount() == network->network().parameterCount());
  std::filesystem::remove(full);
}
