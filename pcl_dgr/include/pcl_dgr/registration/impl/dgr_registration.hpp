#pragma once

#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/dgr_registration.h>
#include <pcl_dgr/registration/register_pair.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/registration/sample_consensus_prerejective.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <type_traits>


namespace pcl_dgr {
namespace detail {

/// The target search tree pcl::Registration::initCompute() builds on every align(): DGR never
/// searches it, so the k-d tree is built only if someone does (getFitnessScore()).
template <typename PointT>
class LazyKdTree : public pcl::search::KdTree<PointT> {
public:
  using Base = pcl::search::KdTree<PointT>;
  using Base::nearestKSearch;
  using Base::radiusSearch;
  using typename Base::IndicesConstPtr;
  using typename Base::PointCloudConstPtr;

  void setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices = IndicesConstPtr()) override
  {
    std::lock_guard<std::mutex> lock(mutex_);
    this->input_ = cloud;
    this->indices_ = indices;
    built_ = false;
  }
  int nearestKSearch(const PointT& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override
  {
    build();
    return Base::nearestKSearch(point, k, k_indices, k_sqr_distances);
  }
  int radiusSearch(const PointT& point, double radius, pcl::Indices& k_indices, std::vector<float>& k_sqr_distances,
                   unsigned int max_nn = 0) const override
  {
    build();
    return Base::radiusSearch(point, radius, k_indices, k_sqr_distances, max_nn);
  }

private:
  void build() const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!built_ && this->input_) {
      const_cast<LazyKdTree*>(this)->Base::setInputCloud(this->input_, this->indices_);
      built_ = true;
    }
  }
  mutable std::mutex mutex_;
  mutable bool built_ = false;
};

/// The clouds and inlier query of one align(), as plain arrays.
template <typename PointT>
pcl_dgr::PairCloud pairCloud(const pcl::PointCloud<PointT>& cloud, const pcl::Indices* indices)
{
  pcl_dgr::PairCloud c;
  c.points = pcl_dgr::frontend::pointsOf(cloud);
  c.normals = pcl_dgr::frontend::normalsOf(cloud);
  c.sensor_origin = cloud.sensor_origin_.template head<3>();
  c.indices = indices;
  return c;
}

/// The descriptors of the points at `rows`, as the front end reads them.
template <typename FeatureT>
pcl_dgr::DescriptorRows descriptorRows(const pcl::PointCloud<FeatureT>& features)
{
  return [&features](const pcl::Indices& rows, std::vector<char>& valid) {
    return pcl_dgr::frontend::toFeatureMatrix(pcl::PointCloud<FeatureT>(features, rows), &valid);
  };
}

template <typename PointT>
void transformCloud(const pcl::PointCloud<PointT>& in, pcl::PointCloud<PointT>& out, const Eigen::Matrix4f& T)
{
  if constexpr (pcl::traits::has_normal_v<PointT>)
    pcl::transformPointCloudWithNormals(in, out, T);
  else
    pcl::transformPointCloud(in, out, T);
}

} // namespace detail
} // namespace pcl_dgr

namespace pcl {

#define PCL_DGR_TPL template <typename PointSource, typename PointTarget, typename FeatureT>
#define PCL_DGR_CLASS DGRRegistration<PointSource, PointTarget, FeatureT>

PCL_DGR_TPL
PCL_DGR_CLASS::DGRRegistration() : DGRRegistration(pcl_dgr::DGRParameters::automatic()) {}

PCL_DGR_TPL
PCL_DGR_CLASS::DGRRegistration(const pcl_dgr::DGRParameters& parameters) : weighting_(pcl_dgr::defaultWeighting())
{
  reg_name_ = "DGRRegistration";
  this->setSearchMethodTarget(pcl::make_shared<pcl_dgr::detail::LazyKdTree<PointTarget>>());
  setParameters(parameters);
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setParameters(const pcl_dgr::DGRParameters& parameters)
{
  parameters_ = parameters;
  max_iterations_ = parameters.safeguard.ransac.max_hypotheses;
  corr_dist_threshold_ =
      parameters.inlier_threshold > 0.0 ? parameters.inlier_threshold : std::sqrt(std::numeric_limits<double>::max());
}

PCL_DGR_TPL
pcl_dgr::DGRParameters PCL_DGR_CLASS::getParameters() const
{
  // The base classes' setters write these two members; PCL's default distance (sqrt of the
  // largest double, "everything is an inlier") means "not given": the threshold follows the voxel.
  pcl_dgr::DGRParameters P = parameters_;
  P.safeguard.ransac.max_hypotheses = max_iterations_;
  P.inlier_threshold = std::isfinite(corr_dist_threshold_) && corr_dist_threshold_ > 0.0 && corr_dist_threshold_ < 1e30
                           ? corr_dist_threshold_
                           : 0.0;
  return P;
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setInputSource(const PointCloudSourceConstPtr& cloud)
{
  this->source_cloud_updated_ = true;
  pcl::PCLBase<PointSource>::setInputCloud(cloud);
  if (user_indices_)
    applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setIndices(const IndicesPtr& indices)
{
  user_indices_ = indices;
  applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setIndices(const IndicesConstPtr& indices)
{
  user_indices_ = indices ? pcl::make_shared<pcl::Indices>(*indices) : IndicesPtr();
  applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setIndices(const PointIndicesConstPtr& indices)
{
  user_indices_ = indices ? pcl::make_shared<pcl::Indices>(indices->indices) : IndicesPtr();
  applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::applyIndices()
{
  bad_indices_.clear();
  if (!user_indices_) {
    pcl::PCLBase<PointSource>::setIndices(IndicesPtr());
    return;
  }
  if (!input_) { // checked again when the source arrives
    pcl::PCLBase<PointSource>::setIndices(user_indices_);
    return;
  }
  auto valid = pcl::make_shared<pcl::Indices>();
  valid->reserve(user_indices_->size());
  for (const auto i : *user_indices_) {
    if (i >= 0 && static_cast<std::size_t>(i) < input_->size())
      valid->push_back(i);
    else if (bad_indices_.empty())
      bad_indices_ = "setIndices() holds index " + std::to_string(i) + ", outside the source cloud of " +
                     std::to_string(input_->size()) + " points";
  }
  pcl::PCLBase<PointSource>::setIndices(bad_indices_.empty() ? user_indices_ : valid);
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setInputTarget(const PointCloudTargetConstPtr& cloud)
{
  target_ = cloud;
  this->target_cloud_updated_ = true;
}

PCL_DGR_TPL
void PCL_DGR_CLASS::fail(const std::string& message)
{
  converged_ = false;
  final_transformation_.setIdentity();
  transformation_.setIdentity();
  result_.converged = false;
  result_.path = pcl_dgr::core::RegistrationPath::None;
  result_.transformation.setIdentity();
  result_.message = message;
  PCL_ERROR("[pcl::%s::computeTransformation] %s\n", reg_name_.c_str(), message.c_str());
}

PCL_DGR_TPL
std::vector<pcl::Indices> PCL_DGR_CLASS::countInliers(const InlierQuery& q,
                                                      const std::vector<Eigen::Matrix4d>& poses) const
{
  return pcl_dgr::countPointInliers(pcl_dgr::detail::pairCloud(*q.source, q.use_subset ? &q.subset : nullptr),
                                    pcl_dgr::detail::pairCloud(*q.target, nullptr), q.threshold, poses);
}

PCL_DGR_TPL
const pcl::Indices& PCL_DGR_CLASS::getInliers() const
{
  if (!inliers_ready_) {
    inliers_ = std::move(countInliers(inlier_query_, {inlier_query_.pose}).front());
    inliers_ready_ = true;
  }
  return inliers_;
}

PCL_DGR_TPL
void PCL_DGR_CLASS::computeTransformation(PointCloudSource& output, const Matrix4& guess)
{
  result_ = pcl_dgr::DGRResult{};
  inliers_.clear();
  inliers_ready_ = true; // none until a pose exists
  inlier_query_ = InlierQuery{};
  nr_iterations_ = 0;
  const pcl_dgr::DGRParameters P = getParameters();

  if (!input_ || input_->empty())
    return fail("the source cloud is empty");
  if (!target_ || target_->empty())
    return fail("the target cloud is empty");
  if (source_features_ && source_features_->size() != input_->size())
    return fail("mismatched feature count: " + std::to_string(source_features_->size()) + " source features for " +
                std::to_string(input_->size()) + " source points");
  if (target_features_ && target_features_->size() != target_->size())
    return fail("mismatched feature count: " + std::to_string(target_features_->size()) + " target features for " +
                std::to_string(target_->size()) + " target points");
  if constexpr (std::is_same_v<FeatureT, pcl::FCGFSignature32>) {
    if (!source_features_ && !target_features_ && P.front_end.descriptor != pcl_dgr::frontend::Descriptor::Fcgf)
      return fail("no FCGF features given: call setSourceFeatures() and setTargetFeatures() (pcl::FCGFEstimation), "
                  "or set front_end.descriptor to FCGF");
  } else if constexpr (!std::is_same_v<FeatureT, pcl::FPFHSignature33>) {
    if (!source_features_ && !target_features_)
      return fail("descriptors of this type cannot be computed internally: call setSourceFeatures() and "
                  "setTargetFeatures()");
  }
  // setIndices(): only those source points take part; every index reported stays an index into input_.
  if (user_indices_)
    applyIndices(); // the caller may have changed the vector since
  if (!bad_indices_.empty())
    return fail(bad_indices_);
  const pcl::Indices* subset = indices_ && !this->fake_indices_ ? indices_.get() : nullptr;

  pcl_dgr::PairCloud source = pcl_dgr::detail::pairCloud(*input_, subset);
  pcl_dgr::PairCloud target = pcl_dgr::detail::pairCloud(*target_, nullptr);
  if (source_features_)
    source.descriptors = pcl_dgr::detail::descriptorRows(*source_features_);
  if (target_features_)
    target.descriptors = pcl_dgr::detail::descriptorRows(*target_features_);
  pcl_dgr::PairContext context;
  context.weighting = weighting_.get();
  context.guess = guess.template cast<double>();
  if constexpr (std::is_same_v<PointSource, PointTarget>)
    context.prerejective = [this](const pcl_dgr::PrerejectiveRequest& request) { return prerejective(request); };
  result_ = pcl_dgr::registerPair(source, target, P, context);

  nr_iterations_ = result_.safeguard_method.empty() ? result_.refinement_iterations : result_.safeguard_hypotheses;
  if (result_.path == pcl_dgr::core::RegistrationPath::None)
    return fail(result_.message);
  inlier_query_.source = input_;
  inlier_query_.target = target_;
  inlier_query_.use_subset = subset != nullptr;
  inlier_query_.subset = subset ? *subset : pcl::Indices{};
  inlier_query_.threshold = result_.inlier_threshold;
  inlier_query_.pose = result_.transformation;
  inliers_ready_ = result_.inliers_counted;
  if (inliers_ready_)
    inliers_ = result_.inliers;
  final_transformation_ = result_.transformation.cast<float>();
  transformation_ = final_transformation_;
  converged_ = result_.converged;
  if (!converged_)
    PCL_WARN("[pcl::%s::computeTransformation] %s\n", reg_name_.c_str(), result_.message.c_str());
  else
    pcl_dgr::detail::transformCloud(output, output, final_transformation_);
}

PCL_DGR_TPL
pcl_dgr::core::SafeguardOutcome PCL_DGR_CLASS::prerejective(const pcl_dgr::PrerejectiveRequest& request) const
{
  pcl_dgr::core::SafeguardOutcome out;
  out.method = "prerejective";
  const pcl_dgr::DGRParameters& P = request.parameters;
  // Prerejective re-matches descriptors itself; NaN descriptors must not reach its k-d tree.
  const auto select = [](const pcl::PointCloud<PointSource>& points, const FeatureCloudConstPtr& features,
                         const pcl_dgr::frontend::FeatureMatrix& descriptors, const pcl::Indices& rows,
                         const std::vector<char>& ok, PointCloudSource& out_points, FeatureCloud& out_features) {
    (void)descriptors;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (ok[i]) {
        out_points.push_back(points[static_cast<std::size_t>(rows[i])]);
        if (features) {
          out_features.push_back((*features)[static_cast<std::size_t>(rows[i])]);
        } else if constexpr (std::is_same_v<FeatureT, pcl::FPFHSignature33> ||
                             std::is_same_v<FeatureT, pcl::FCGFSignature32>) {
          // Descriptors the pipeline computed: copied only into a type of their length.
          constexpr int dims = static_cast<int>(sizeof(FeatureT::histogram) / sizeof(float));
          if (descriptors.cols() != dims)
            return false;
          FeatureT f;
          std::copy_n(descriptors.row(static_cast<Eigen::Index>(i)).data(), dims, f.histogram);
          out_features.push_back(f);
        }
      }
    return out_features.size() == out_points.size();
  };
  auto s = pcl::make_shared<PointCloudSource>();
  auto t = pcl::make_shared<PointCloudSource>();
  auto sf = pcl::make_shared<FeatureCloud>();
  auto tf = pcl::make_shared<FeatureCloud>();
  if (!select(*input_, source_features_, request.source_descriptors, request.source_points, request.source_valid, *s,
              *sf) ||
      !select(*target_, target_features_, request.target_descriptors, request.target_points, request.target_valid, *t,
              *tf)) {
    out.message = "the prerejective safeguard matches descriptors of the class's feature type, and the descriptors "
                  "the front end computed are of another length (front_end.descriptor and FeatureT disagree)";
    return out;
  }
  pcl::SampleConsensusPrerejective<PointSource, PointSource, FeatureT> sac;
  sac.setInputSource(s);
  sac.setSourceFeatures(sf);
  sac.setInputTarget(t);
  sac.setTargetFeatures(tf);
  sac.setMaximumIterations(P.safeguard.ransac.max_hypotheses);
  sac.setNumberOfSamples(P.safeguard.ransac.sample_size);
  sac.setCorrespondenceRandomness(P.safeguard.correspondence_randomness);
  sac.setSimilarityThreshold(static_cast<float>(P.safeguard.ransac.edge_length_similarity));
  sac.setMaxCorrespondenceDistance(P.inlierThreshold(request.voxel_size));
  sac.setInlierFraction(static_cast<float>(P.confidence.inlier_fraction));
  // SampleConsensusPrerejective draws from the process-wide rand(); reseeding it would change
  // the caller's random state, so this option is not deterministic per seed (docs/design_decisions.md).
  PointCloudSource aligned;
  sac.align(aligned);
  out.ok = sac.hasConverged();
  out.hypotheses = P.safeguard.ransac.max_hypotheses;
  out.transform = pcl_dgr::core::RigidTransform::fromMatrix(sac.getFinalTransformation().template cast<double>());
  out.num_inliers = static_cast<int>(sac.getInliers().size());
  out.fitness = s->empty() ? 0.0 : static_cast<double>(out.num_inliers) / s->size();
  if (!out.ok)
    out.message = "SampleConsensusPrerejective did not converge";
  return out;
}

#undef PCL_DGR_CLASS
#undef PCL_DGR_TPL

} // namespace pcl
