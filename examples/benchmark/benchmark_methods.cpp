#include "benchmark/benchmark_methods.h"
#include "common/parameter_flags.h"

#include <pcl_dgr/core/inlier_network.h>
#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/registration/correspondence_rejection_sample_consensus.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include <chrono>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace pcl_dgr_bench {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

enum class DgrVariant { Full, NoSafeguard, Uniform, WithIcp, NoIcp, Oracle, PrerejectiveSafeguard, UniformSafeguard };

class DgrMethod : public Method {
public:
  DgrMethod(std::string name, DgrVariant variant, std::string model_path, ParameterOverrides overrides,
            std::string preset)
      : name_(std::move(name)), variant_(variant), model_path_(std::move(model_path)), overrides_(std::move(overrides)),
        preset_(std::move(preset))
  {
    if (!model_path_.empty())
      network_ = pcl_dgr::core::InlierNetwork::load(model_path_);
    parameters(0.05); // reject bad overrides now, not in the middle of a run
  }
  std::string name() const override { return name_; }
  std::string settings() const override
  {
    const pcl_dgr::DGRParameters p = parameters(0.05);
    std::ostringstream s;
    s << "pcl::DGRRegistration, weighting " << weightingName() << (model_path_.empty() ? "" : " (" + model_path_ + ")")
      << ", safeguard " << (p.safeguard.enabled ? pcl_dgr::toString(p.safeguard.method) : "off") << ", refinement "
      << (p.refinement.enabled ? pcl_dgr::core::toString(p.refinement.options.solver) : "off") << ", ICP "
      << (p.icp.enabled ? "on" : "off");
    for (const auto& kv : overrides_)
      s << ", " << kv.first << "=" << kv.second;
    return s.str();
  }
  bool usesGlobalRandomState() const override { return variant_ == DgrVariant::PrerejectiveSafeguard; }

  MethodOutput run(const MethodInput& in) const override
  {
    pcl::DGRRegistration<pcl::PointXYZ> dgr(parameters(in.voxel_size));
    switch (variant_) {
    case DgrVariant::Uniform: dgr.setWeighting(std::make_shared<pcl_dgr::core::UniformWeighting>()); break;
    case DgrVariant::Oracle:
      dgr.setWeighting(std::make_shared<pcl_dgr::core::GroundTruthWeighting>(in.problem.ground_truth));
      break;
    default: // the library's default weighting stage, or the --model file's network
      if (network_)
        dgr.setWeighting(std::make_shared<pcl_dgr::core::ConvNet6DWeighting>(network_));
      break;
    }
    dgr.setInputSource(in.moved_source);
    dgr.setSourceFeatures(in.source.features);
    dgr.setInputTarget(in.target.voxels);
    dgr.setTargetFeatures(in.target.features);
    Cloud aligned;
    const auto t0 = Clock::now();
    dgr.align(aligned);
    MethodOutput out;
    out.seconds = since(t0);
    const pcl_dgr::DGRResult& r = dgr.getResult();
    out.converged = r.converged;
    out.transform = r.transformation;
    out.path = pcl_dgr::core::toString(r.path);
    out.unguided = r.weights.empty();
    out.voxels_across = r.voxels_across;
    if (r.path != pcl_dgr::core::RegistrationPath::None) {
      out.confidence = r.confidence;
      out.confidence_features = r.confidence_features;
    }
    for (const auto& s : r.timings.stages)
      if (s.first != "total")
        out.timings.add(s.first, s.second);
    {
      const double threshold = 2.0 * in.voxel_size;
      const auto within = [&](const Eigen::Matrix4d& T, const pcl::Correspondence& c) {
        const Eigen::Vector3d x = (*in.moved_source)[c.index_query].getVector3fMap().cast<double>();
        const Eigen::Vector3d y = (*in.target.voxels)[c.index_match].getVector3fMap().cast<double>();
        return (T.topLeftCorner<3, 3>() * x + T.topRightCorner<3, 1>() - y).norm() < threshold;
      };
      out.correspondences = static_cast<int>(r.correspondences.size());
      out.gt_inliers = out.pose_inliers = 0;
      for (const auto& c : r.correspondences) {
        out.gt_inliers += within(in.problem.ground_truth, c);
        out.pose_inliers += within(r.transformation, c);
      }
    }
    if (r.weighting == "convnet6d" && r.weights.size() == r.correspondences.size()) {
      const Eigen::Matrix3d R = in.problem.ground_truth.topLeftCorner<3, 3>();
      const Eigen::Vector3d t = in.problem.ground_truth.topRightCorner<3, 1>();
      const double radius = 4.0 * in.voxel_size;
      out.scores = r.weights;
      out.labels.reserve(r.correspondences.size());
      for (const auto& c : r.correspondences) {
        const Eigen::Vector3d x = (*in.moved_source)[c.index_query].getVector3fMap().cast<double>();
        const Eigen::Vector3d y = (*in.target.voxels)[c.index_match].getVector3fMap().cast<double>();
        out.labels.push_back((R * x + t - y).norm() < radius);
      }
    }
    return out;
  }

private:
  std::string weightingName() const
  {
    switch (variant_) {
    case DgrVariant::Uniform: return "uniform";
    case DgrVariant::Oracle: return "oracle (ground-truth labels)";
    default: return "library default";
    }
  }
  pcl_dgr::DGRParameters parameters(double voxel) const
  {
    pcl_dgr::DGRParameters p = pcl_dgr::DGRParameters::preset(preset_);
    for (const auto& kv : overrides_)
      pcl_dgr_cli::setParameter(p, kv.first, kv.second);
    p.voxel_size = voxel;
    p.front_end.downsample = false; // every method gets the same voxelised points
    switch (variant_) {
    case DgrVariant::NoSafeguard: p.safeguard.enabled = false; break;
    // "Without the network": uniform weights through the same DGR path; a safeguard would hide
    // what the weights contribute (with it, uniform weights are just the safeguard).
    case DgrVariant::Uniform: p.safeguard.enabled = false; break;
    case DgrVariant::WithIcp: p.icp.enabled = true; break;
    case DgrVariant::NoIcp: p.icp.enabled = false; break;
    case DgrVariant::PrerejectiveSafeguard: // with the tutorial's sampling, as before the settings were shared
      p.safeguard.method = pcl_dgr::SafeguardMethod::Prerejective;
      p.safeguard.ransac.max_hypotheses = 50000;
      p.safeguard.ransac.sample_size = 3;
      p.safeguard.correspondence_randomness = 5;
      p.safeguard.ransac.edge_length_similarity = 0.9;
      break;
    case DgrVariant::UniformSafeguard: p.safeguard.method = pcl_dgr::SafeguardMethod::CorrespondenceRansac; break;
    default: break;
    }
    return p;
  }
  std::string name_;
  DgrVariant variant_;
  std::string model_path_;
  pcl_dgr::core::InlierNetwork::Ptr network_;
  ParameterOverrides overrides_;
  std::string preset_;
};

// PCL's tutorial settings ("Robust pose estimation of rigid objects", leaf 5 mm) scaled to the voxel.
class PrerejectiveMethod : public Method {
public:
  std::string name() const override { return "pcl_prerejective"; }
  std::string settings() const override
  {
    return "pcl::SampleConsensusPrerejective, tutorial settings scaled to the voxel: 50000 iterations, 3 samples, "
           "correspondence randomness 5, similarity 0.95, max distance 2.5 voxels, inlier fraction 0.25";
  }
  bool usesGlobalRandomState() const override { return true; }
  MethodOutput run(const MethodInput& in) const override
  {
    // NaN descriptors would reach prerejective's k-d tree; keep only valid points, as a user would.
    auto src = pcl::make_shared<Cloud>(), tgt = pcl::make_shared<Cloud>();
    auto sf = pcl::make_shared<Features>(), tf = pcl::make_shared<Features>();
    for (std::size_t i = 0; i < in.moved_source->size(); ++i)
      if (in.source.valid[i]) {
        src->push_back((*in.moved_source)[i]);
        sf->push_back((*in.source.features)[i]);
      }
    for (std::size_t i = 0; i < in.target.voxels->size(); ++i)
      if (in.target.valid[i]) {
        tgt->push_back((*in.target.voxels)[i]);
        tf->push_back((*in.target.features)[i]);
      }
    pcl::SampleConsensusPrerejective<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33> align;
    align.setInputSource(src);
    align.setSourceFeatures(sf);
    align.setInputTarget(tgt);
    align.setTargetFeatures(tf);
    align.setMaximumIterations(50000);
    align.setNumberOfSamples(3);
    align.setCorrespondenceRandomness(5);
    align.setSimilarityThreshold(0.95f);
    align.setMaxCorrespondenceDistance(2.5 * in.voxel_size);
    align.setInlierFraction(0.25f);
    std::srand(static_cast<unsigned>(in.seed));
    Cloud aligned;
    const auto t0 = Clock::now();
    align.align(aligned);
    MethodOutput out;
    out.seconds = since(t0);
    out.timings.add("registration", out.seconds);
    out.converged = align.hasConverged();
    out.transform = align.getFinalTransformation().cast<double>();
    out.path = "prerejective";
    return out;
  }
};

// RANSAC over the putative correspondences with PCL's CorrespondenceRejectorSampleConsensus.
class PclRansacMethod : public Method {
public:
  std::string name() const override { return "pcl_ransac"; }
  std::string settings() const override
  {
    return "pcl::registration::CorrespondenceRejectorSampleConsensus on the same nearest-neighbour correspondences "
           "as DGR, threshold 2 voxels, at most 80000 iterations (PCL's adaptive stop), no refit";
  }
  MethodOutput run(const MethodInput& in) const override
  {
    MethodOutput out;
    const auto t0 = Clock::now();
    const pcl_dgr::frontend::FeatureMatches m = pcl_dgr::frontend::matchFeatures(
        in.source.descriptors, in.target.descriptors, &in.source.valid, &in.target.valid);
    auto corr = pcl::make_shared<pcl::Correspondences>();
    for (std::size_t k = 0; k < m.size(); ++k)
      corr->emplace_back(m.source[k], m.target[k], m.squared_distance[k]);
    out.timings.add("matching", since(t0));
    const auto t1 = Clock::now();
    pcl::registration::CorrespondenceRejectorSampleConsensus<pcl::PointXYZ> rej;
    rej.setInputSource(in.moved_source);
    rej.setInputTarget(in.target.voxels);
    rej.setInlierThreshold(2.0 * in.voxel_size);
    rej.setMaximumIterations(80000);
    rej.setRefineModel(false);
    rej.setInputCorrespondences(corr);
    pcl::Correspondences inliers;
    rej.getCorrespondences(inliers);
    out.timings.add("ransac", since(t1));
    out.seconds = since(t0);
    out.transform = rej.getBestTransformation().cast<double>();
    out.converged = inliers.size() >= 3 && !out.transform.isIdentity();
    out.path = "ransac";
    return out;
  }
};

} // namespace

std::vector<std::string> methodNames()
{
  return {"dgr",
          "dgr_no_safeguard",
          "dgr_uniform",
          "dgr_icp",
          "dgr_no_icp",
          "dgr_oracle",
          "dgr_sg_uniform",
          "dgr_sg_prerejective",
          "pcl_prerejective",
          "pcl_ransac",
          "o3d_ransac_100k",
          "o3d_ransac_1m",
          "o3d_fgr"};
}

std::vector<std::string> defaultMethodNames()
{
  // ICP is part of the default pipeline, so the "+ ICP" variant is "dgr" itself; dgr_no_icp shows what ICP adds.
  std::vector<std::string> names = {"dgr",        "dgr_sg_uniform",   "dgr_no_safeguard", "dgr_uniform",
                                    "dgr_no_icp", "pcl_prerejective", "pcl_ransac"};
  if (open3dAvailable())
    for (const char* n : {"o3d_ransac_100k", "o3d_ransac_1m", "o3d_fgr"})
      names.push_back(n);
  return names;
}

std::unique_ptr<Method> makeMethod(const std::string& name, const std::string& model_path, const ParameterOverrides& o,
                                   const std::string& preset)
{
  if (name == "dgr")
    return std::make_unique<DgrMethod>(name, DgrVariant::Full, model_path, o, preset);
  if (name == "dgr_no_safeguard")
    return std::make_unique<DgrMethod>(name, DgrVariant::NoSafeguard, model_path, o, preset);
  if (name == "dgr_uniform")
    return std::make_unique<DgrMethod>(name, DgrVariant::Uniform, model_path, o, preset);
  if (name == "dgr_icp")
    return std::make_unique<DgrMethod>(name, DgrVariant::WithIcp, model_path, o, preset);
  if (name == "dgr_no_icp")
    return std::make_unique<DgrMethod>(name, DgrVariant::NoIcp, model_path, o, preset);
  if (name == "dgr_oracle")
    return std::make_unique<DgrMethod>(name, DgrVariant::Oracle, model_path, o, preset);
  if (name == "dgr_sg_uniform")
    return std::make_unique<DgrMethod>(name, DgrVariant::UniformSafeguard, model_path, o, preset);
  if (name == "dgr_sg_prerejective")
    return std::make_unique<DgrMethod>(name, DgrVariant::PrerejectiveSafeguard, model_path, o, preset);
  if (name == "pcl_prerejective")
    return std::make_unique<PrerejectiveMethod>();
  if (name == "pcl_ransac")
    return std::make_unique<PclRansacMethod>();
  if (name.rfind("o3d_", 0) == 0) {
    if (!open3dAvailable())
      throw std::invalid_argument("method '" + name +
                                  "' needs Open3D, which this build does not have "
                                  "(install libopen3d-dev and reconfigure)");
    return makeOpen3dMethod(name);
  }
  throw std::invalid_argument("unknown method '" + name + "'");
}

} // namespace pcl_dgr_bench
