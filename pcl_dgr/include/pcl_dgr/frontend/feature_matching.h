#pragma once
/// @file Putative correspondences by exact nearest neighbour in feature space.

#include <pcl/point_cloud.h>
#include <pcl/point_representation.h>

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief Descriptors as a dense row-major matrix, one row per point.
using FeatureMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// @brief How nearest neighbours are searched.
enum class MatchSearch {
  /// Exact brute force for small problems (a matrix product, fastest up to ~30k x 30k
  /// descriptors), the approximate k-d tree above that.
  Auto,
  BruteForce,
  /// FLANN's single k-d tree, exact: sub-quadratic, but in 33 dimensions it still visits much
  /// of the tree.
  KdTree,
  /// The same tree searched with FLANN's error bound `approximate_eps`: the squared distance of the
  /// match returned is within (1 + eps) of the nearest descriptor's. Deterministic.
  ApproximateKdTree
};

/// @brief Options of the matcher.
struct MatchOptions {
  /// Keep only pairs that are each other's nearest neighbour. The reference does not (one direction,
  /// every source point gets a match), which is the default.
  bool mutual = false;
  MatchSearch search = MatchSearch::Auto;
  /// Auto switches to the approximate k-d tree when source x target rows exceed this.
  double brute_force_limit = 9e8;
  /// Error bound of MatchSearch::ApproximateKdTree (benchmarks/README.md "Cost as a function of N" measures
  /// what it keeps).
  float approximate_eps = 2.0f;
};

/// @brief Putative correspondences: source[k] <-> target[k], with squared feature distance.
struct FeatureMatches {
  std::vector<int> source;
  std::vector<int> target;
  std::vector<float> squared_distance;
  std::size_t size() const { return source.size(); }
};

/// @brief For every valid source row, the exact nearest valid target row (ties: lowest index).
/// Brute force computes |a|^2 + |b|^2 - 2 a.b blockwise with a matrix product; the k-d tree is
/// FLANN's exact single-tree index. Both run in parallel over source rows and do not depend on
/// the thread count.
/// @param source_valid, target_valid optional masks (non-zero = usable descriptor)
/// @throws std::invalid_argument if the descriptor lengths differ.
FeatureMatches matchFeatures(const FeatureMatrix& source, const FeatureMatrix& target,
                             const std::vector<char>* source_valid = nullptr,
                             const std::vector<char>* target_valid = nullptr, const MatchOptions& options = {});

/// @brief For every valid source row, its k nearest valid target rows (fewer when the target has
/// fewer), nearest first, source by source: the pool SampleConsensusPrerejective's correspondence
/// randomness draws from. FLANN's exact single k-d tree; does not depend on the thread count.
/// @throws std::invalid_argument if the descriptor lengths differ or k < 1.
FeatureMatches matchFeaturesKNearest(const FeatureMatrix& source, const FeatureMatrix& target, int k,
                                     const std::vector<char>* source_valid = nullptr,
                                     const std::vector<char>* target_valid = nullptr);

namespace detail {
template <typename T, typename = void>
struct HasDescriptorSize : std::false_type {};
template <typename T>
struct HasDescriptorSize<T, std::void_t<decltype(T::descriptorSize())>> : std::true_type {};
} // namespace detail

/// @brief Copies any PCL descriptor cloud into a FeatureMatrix through its PointRepresentation.
/// Rows with a non-finite entry are marked invalid in `valid`.
/// @throws std::invalid_argument when the point representation covers fewer dimensions than the
/// descriptor declares (PCL's DefaultPointRepresentation silently uses 3 for unregistered types).
template <typename FeatureT>
FeatureMatrix toFeatureMatrix(const pcl::PointCloud<FeatureT>& features, std::vector<char>* valid = nullptr)
{
  pcl::DefaultPointRepresentation<FeatureT> representation;
  const int dims = representation.getNumberOfDimensions();
  if constexpr (detail::HasDescriptorSize<FeatureT>::value) {
    if (dims != FeatureT::descriptorSize())
      throw std::invalid_argument("the point representation of this descriptor type covers " + std::to_string(dims) +
                                  " of its " + std::to_string(FeatureT::descriptorSize()) +
                                  " dimensions: specialise pcl::DefaultPointRepresentation for it");
  }
  FeatureMatrix m(static_cast<Eigen::Index>(features.size()), dims);
  if (valid)
    valid->assign(features.size(), 1);
  for (std::size_t i = 0; i < features.size(); ++i) {
    representation.copyToFloatArray(features[i], m.row(static_cast<Eigen::Index>(i)).data());
    if (valid && !m.row(static_cast<Eigen::Index>(i)).allFinite())
      (*valid)[i] = 0;
  }
  return m;
}

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
