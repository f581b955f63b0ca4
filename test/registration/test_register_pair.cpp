// pcl_dgr::registerPair, the pipeline on plain arrays: the same pose as pcl::DGRRegistration on the
// same points, whatever container holds them, and the same refusals of bad input.
#include "registration_test_utils.h"

#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/dgr_registration.h>
#include <pcl_dgr/registration/register_pair.h>

#include <cmath>
#include <limits>

using namespace pcl_dgr_test;

namespace {

struct Pair {
  pcl::PointCloud<pcl::PointXYZ>::Ptr source, target;
  Eigen::Matrix4d truth;
};

Pair redkitchenPair()
{
  const auto pair = pairList("3dmatch/pairs.txt").front();
  const Eigen::Matrix4d motion = randomMotion(5);
  return {moved(*rawCloud(pair.source_path), motion), rawCloud(pair.target_path), pair.ground_truth * motion.inverse()};
}

// The pair's points in Eigen matrices (3 x N, column-major: packed x, y, z) and registerPair's
// views of them: no PCL type in sight. Not copyable, as the views point into the matrices.
struct PackedPair {
  explicit PackedPair(const Pair& p)
      : source(p.source->getMatrixXfMap(3, 4, 0)), target(p.target->getMatrixXfMap(3, 4, 0))
  {
    src.points = {source.data(), 3, static_cast<std::size_t>(source.cols())};
    tgt.points = {target.data(), 3, static_cast<std::size_t>(target.cols())};
  }
  PackedPair(const PackedPair&) = delete;
  PackedPair& operator=(const PackedPair&) = delete;

  const Eigen::Matrix3Xf source, target;
  pcl_dgr::PairCloud src, tgt;
};

} // namespace

TEST_CASE("registerPair on packed arrays gives DGRRegistration's pose on the PCL clouds", "[integration][3dmatch]")
{
  const Pair p = redkitchenPair();
  pcl::DGRRegistration<pcl::PointXYZ> dgr;
  pcl::PointCloud<pcl::PointXYZ> aligned;
  dgr.setInputSource(p.source);
  dgr.setInputTarget(p.target);
  dgr.align(aligned);
  REQUIRE(dgr.hasConverged());

  const PackedPair packed(p);
  const pcl_dgr::PairCloud &src = packed.src, &tgt = packed.tgt;
  const auto weighting = pcl_dgr::defaultWeighting();
  pcl_dgr::PairContext context;
  context.weighting = weighting.get();
  const pcl_dgr::DGRResult r = pcl_dgr::registerPair(src, tgt, pcl_dgr::DGRParameters::automatic(), context);

  CHECK(r.converged);
  CHECK(r.path == dgr.getResult().path);
  CHECK(r.transformation == dgr.getResult().transformation);
  CHECK(r.confidence == dgr.getResult().confidence);
  CHECK(r.correspondences.size() == dgr.getResult().correspondences.size());
  CHECK(rotationErrorDeg(r.transformation, p.truth) < 5.0);
  CHECK(translationError(r.transformation, p.truth) < 0.1);
  CHECK(r.timings.get("total") > 0.0);
}

TEST_CASE("registerPair: descriptors given as a matrix, and indices, as the PCL adapter's", "[integration][3dmatch]")
{
  const auto pair = pairList("3dmatch/pairs.txt").front();
  const PreparedCloud& s = prepared(pair.source_path, 0.05);
  const PreparedCloud& t = prepared(pair.target_path, 0.05);
  pcl::Indices half;
  for (std::size_t i = 0; i < s.voxels->size(); i += 2)
    half.push_back(static_cast<pcl::index_t>(i));

  pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::indoor();
  params.confidence.inlier_fraction = 0.05; // counts the point inliers inside registerPair
  pcl::DGRRegistration<pcl::PointXYZ> dgr(params);
  dgr.setInputSource(s.voxels);
  dgr.setSourceFeatures(s.features);
  dgr.setInputTarget(t.voxels);
  dgr.setTargetFeatures(t.features);
  dgr.setIndices(pcl::make_shared<pcl::Indices>(half));
  pcl::PointCloud<pcl::PointXYZ> aligned;
  dgr.align(aligned);

  const pcl_dgr::frontend::FeatureMatrix sd = pcl_dgr::frontend::toFeatureMatrix(*s.features);
  const pcl_dgr::frontend::FeatureMatrix td = pcl_dgr::frontend::toFeatureMatrix(*t.features);
  pcl_dgr::PairCloud src, tgt;
  src.points = pcl_dgr::frontend::pointsOf(*s.voxels);
  src.indices = &half;
  src.descriptors = pcl_dgr::descriptorRowsOf(sd);
  tgt.points = pcl_dgr::frontend::pointsOf(*t.voxels);
  tgt.descriptors = pcl_dgr::descriptorRowsOf(td);
  const auto weighting = pcl_dgr::defaultWeighting();
  pcl_dgr::PairContext context;
  context.weighting = weighting.get();
  const pcl_dgr::DGRResult r = pcl_dgr::registerPair(src, tgt, params, context);

  CHECK(r.transformation == dgr.getResult().transformation);
  CHECK(r.converged == dgr.hasConverged());
  REQUIRE(r.inliers_counted);
  CHECK(r.inliers == dgr.getInliers());
  CHECK(!r.inliers.empty());
  for (const auto& c : r.correspondences)
    CHECK(c.index_query % 2 == 0); // only the selected source points, as input indices
}

TEST_CASE("registerPair refuses bad input with a reason", "[registration]")
{
  const std::vector<Eigen::Vector3f> some{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  const std::vector<Eigen::Vector3f> none;
  pcl_dgr::PairCloud a, b, empty;
  a.points = pcl_dgr::frontend::viewOf(some);
  b.points = pcl_dgr::frontend::viewOf(some);
  empty.points = pcl_dgr::frontend::viewOf(none);
  const pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::indoor();

  pcl_dgr::DGRResult r = pcl_dgr::registerPair(empty, b, params);
  CHECK(r.path == pcl_dgr::core::RegistrationPath::None);
  CHECK(!r.converged);
  CHECK(r.message.find("source cloud is empty") != std::string::npos);

  const pcl::Indices outside{0, 7};
  pcl_dgr::PairCloud indexed = a;
  indexed.indices = &outside;
  r = pcl_dgr::registerPair(indexed, b, params);
  CHECK(r.message.find("index 7") != std::string::npos);

  pcl_dgr::PairContext context;
  context.guess(0, 3) = std::numeric_limits<double>::quiet_NaN();
  r = pcl_dgr::registerPair(a, b, params, context);
  CHECK(r.message.find("guess is not finite") != std::string::npos);
}

TEST_CASE("DGRParameters::validate refuses settings that another one would override", "[registration]")
{
  pcl_dgr::DGRParameters p = pcl_dgr::DGRParameters::indoor();
  CHECK(p.validate().empty());
  p.refinement.options.quantization_size = 0.2; // follows refinement_quantization_factor x voxel
  CHECK(p.validate().find("refinement.quantization_factor") != std::string::npos);
  const std::vector<Eigen::Vector3f> some{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  pcl_dgr::PairCloud a;
  a.points = pcl_dgr::frontend::viewOf(some);
  const pcl_dgr::DGRResult r = pcl_dgr::registerPair(a, a, p);
  CHECK(r.message.find("invalid parameters") != std::string::npos);
}

TEST_CASE("A pose without the network's weights is scored by the out-of-domain calibration",
          "[integration][confidence]")
{
  const Pair p = redkitchenPair();
  const PackedPair packed(p);
  const pcl_dgr::PairCloud &src = packed.src, &tgt = packed.tgt;
  const pcl_dgr::DGRParameters parameters = pcl_dgr::DGRParameters::automatic();
  const auto network = pcl_dgr::core::ConfidenceModel::defaultModel();
  const auto out_of_domain = pcl_dgr::core::ConfidenceModel::outOfDomainModel();

  const auto weighting = pcl_dgr::defaultWeighting();
  pcl_dgr::PairContext weighed;
  weighed.weighting = weighting.get();
  const pcl_dgr::DGRResult with_weights = pcl_dgr::registerPair(src, tgt, parameters, weighed);
  CHECK(with_weights.confidence_features.unweighted == 0.0);
  CHECK(with_weights.voxels_across >= parameters.confidence.min_voxels_across);
  CHECK(with_weights.confidence == network.predict(with_weights.confidence_features));

  const pcl_dgr::DGRResult without = pcl_dgr::registerPair(src, tgt, parameters, pcl_dgr::PairContext{});
  CHECK(without.confidence_features.unweighted == 1.0);
  CHECK(without.confidence == out_of_domain.predict(without.confidence_features));
  // The network's calibration reads the missing weight sum as evidence; the other one does not.
  CHECK(without.confidence != network.predict(without.confidence_features));
  CHECK(rotationErrorDeg(without.transformation, p.truth) < 5.0);
}

TEST_CASE("The second opinion runs only for an untrusted pose and replaces it only by a more trusted one",
          "[integration][confidence]")
{
  const Pair p = redkitchenPair();
  const PackedPair packed(p);
  const pcl_dgr::PairCloud &src = packed.src, &tgt = packed.tgt;
  const auto weighting = pcl_dgr::defaultWeighting();
  pcl_dgr::PairContext context;
  context.weighting = weighting.get();

  pcl_dgr::DGRParameters on = pcl_dgr::DGRParameters::automatic(), off = on;
  REQUIRE(on.safeguard.second_opinion.alternatives > 0);
  off.safeguard.second_opinion.alternatives = 0;
  // A trusted pose: no search, nothing changes.
  const pcl_dgr::DGRResult trusted = pcl_dgr::registerPair(src, tgt, on, context);
  REQUIRE(trusted.converged);
  CHECK_FALSE(trusted.second_opinion);
  CHECK(trusted.transformation == pcl_dgr::registerPair(src, tgt, off, context).transformation);

  // Nothing trusted (min_confidence 1): the alternatives are searched; a replacement must be
  // clearly more trusted than the pose it replaces, and a right pose stays right.
  on.confidence.min_confidence = off.confidence.min_confidence = 1.0;
  const pcl_dgr::DGRResult first = pcl_dgr::registerPair(src, tgt, off, context);
  const pcl_dgr::DGRResult second = pcl_dgr::registerPair(src, tgt, on, context);
  CHECK(second.timings.get("second_opinion") > 0.0);
  if (second.second_opinion) {
    CHECK(second.confidence > first.confidence);
    CHECK(second.path == pcl_dgr::core::RegistrationPath::Safeguard);
  } else {
    CHECK(second.transformation == first.transformation);
  }
  CHECK(rotationErrorDeg(second.transformation, p.truth) < 5.0);

  // Screening off refines every further pose; the screen only drops poses that could not win.
  pcl_dgr::DGRParameters unscreened = on;
  unscreened.safeguard.second_opinion.screen_log_odds = std::numeric_limits<double>::infinity();
  REQUIRE(unscreened.validate().empty());
  const pcl_dgr::DGRResult all = pcl_dgr::registerPair(src, tgt, unscreened, context);
  CHECK(all.second_opinion == second.second_opinion);
  CHECK(all.transformation.isApprox(second.transformation, 1e-9));
  CHECK(std::isinf(pcl_dgr::DGRParameters::outdoor().safeguard.second_opinion.screen_log_odds));

  // One more candidate from compatibility consensus (on outdoors): judged as the others, so a
  // right pose stays right, and it is chosen only when more trusted.
  CHECK(pcl_dgr::DGRParameters::outdoor().safeguard.second_opinion.compatibility);
  CHECK_FALSE(on.safeguard.second_opinion.compatibility);
  pcl_dgr::DGRParameters with_compatibility = on;
  with_compatibility.safeguard.second_opinion.compatibility = true;
  const pcl_dgr::DGRResult compatible = pcl_dgr::registerPair(src, tgt, with_compatibility, context);
  CHECK(rotationErrorDeg(compatible.transformation, p.truth) < 5.0);
  CHECK(compatible.confidence >= second.confidence - 1e-12);

  on.safeguard.second_opinion.screen_log_odds = -1.0;
  CHECK(on.validate().find("screen_log_odds") != std::string::npos);
  on.safeguard.second_opinion.screen_log_odds = 4.0;
  on.safeguard.second_opinion.hypotheses = 0;
  CHECK(on.validate().find("second_opinion") != std::string::npos);
}
