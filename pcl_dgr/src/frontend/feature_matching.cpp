#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/nearest_descriptor.h>

#include <flann/flann.hpp>

#include <algorithm>
#include <limits>

namespace pcl_dgr {
namespace frontend {

namespace {

// Rows usable for matching, compacted, with their original indices.
struct Compact {
  FeatureMatrix rows;
  std::vector<int> index;
};

Compact compact(const FeatureMatrix& m, const std::vector<char>* valid)
{
  Compact c;
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    if ((!valid || (*valid)[static_cast<size_t>(i)]) && m.row(i).allFinite())
      c.index.push_back(static_cast<int>(i));
  c.rows.resize(static_cast<Eigen::Index>(c.index.size()), m.cols());
  for (size_t k = 0; k < c.index.size(); ++k)
    c.rows.row(static_cast<Eigen::Index>(k)) = m.row(c.index[k]);
  return c;
}

// Nearest row of `b` for every row of `a` (indices into b); ties go to the lowest index.
std::vector<int> nearest(const FeatureMatrix& a, const FeatureMatrix& b)
{
  std::vector<int> best(static_cast<size_t>(a.rows()), -1);
  nearestDescriptorRows(a.data(), a.rows(), b.data(), b.rows(), static_cast<int>(a.cols()), best.data());
  return best;
}

// Nearest neighbours with FLANN's single k-d tree (its leaf size 15 is PCL's choice too); eps 0
// is exact, eps > 0 returns a neighbour within (1 + eps) of the nearest distance.
std::vector<int> nearestKdTree(const FeatureMatrix& a, const FeatureMatrix& b, float eps)
{
  const Eigen::Index na = a.rows(), nb = b.rows();
  std::vector<int> best(static_cast<size_t>(na), -1);
  if (nb == 0 || na == 0)
    return best;
  flann::Matrix<float> data(const_cast<float*>(b.data()), static_cast<size_t>(nb), static_cast<size_t>(b.cols()));
  flann::Index<flann::L2_Simple<float>> index(data, flann::KDTreeSingleIndexParams(15));
  index.buildIndex();
  flann::SearchParams params(-1, eps);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < na; ++i) {
    int idx = -1;
    float dist = 0.0f;
    flann::Matrix<float> query(const_cast<float*>(a.row(i).data()), 1, static_cast<size_t>(a.cols()));
    flann::Matrix<int> indices(&idx, 1, 1);
    flann::Matrix<float> dists(&dist, 1, 1);
    index.knnSearch(query, indices, dists, 1, params);
    best[static_cast<size_t>(i)] = idx;
  }
  return best;
}

std::vector<int> nearestAny(const FeatureMatrix& a, const FeatureMatrix& b, const MatchOptions& options)
{
  switch (options.search) {
  case MatchSearch::BruteForce: return nearest(a, b);
  case MatchSearch::KdTree: return nearestKdTree(a, b, 0.0f);
  case MatchSearch::ApproximateKdTree: return nearestKdTree(a, b, options.approximate_eps);
  case MatchSearch::Auto: break;
  }
  const bool large = static_cast<double>(a.rows()) * static_cast<double>(b.rows()) > options.brute_force_limit;
  return large ? nearestKdTree(a, b, options.approximate_eps) : nearest(a, b);
}

} // namespace

FeatureMatches matchFeaturesKNearest(const FeatureMatrix& source, const FeatureMatrix& target, int k,
                                     const std::vector<char>* source_valid, const std::vector<char>* target_valid)
{
  if (k < 1)
    throw std::invalid_argument("k must be at least 1");
  if (source.rows() > 0 && target.rows() > 0 && source.cols() != target.cols())
    throw std::invalid_argument("source and target descriptors differ in length (" + std::to_string(source.cols()) +
                                " vs " + std::to_string(target.cols()) + ")");
  FeatureMatches matches;
  const Compact s = compact(source, source_valid), t = compact(target, target_valid);
  const Eigen::Index ns = s.rows.rows(), nt = t.rows.rows();
  if (ns == 0 || nt == 0)
    return matches;
  const int kk = static_cast<int>(std::min<Eigen::Index>(k, nt));
  flann::Matrix<float> data(const_cast<float*>(t.rows.data()), static_cast<size_t>(nt),
                            static_cast<size_t>(t.rows.cols()));
  flann::Index<flann::L2_Simple<float>> index(data, flann::KDTreeSingleIndexParams(15));
  index.buildIndex();
  const flann::SearchParams params(-1, 0.0f);
  std::vector<int> idx(static_cast<size_t>(ns) * static_cast<size_t>(kk), -1);
  std::vector<float> dist(idx.size(), 0.0f);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < ns; ++i) {
    flann::Matrix<float> query(const_cast<float*>(s.rows.row(i).data()), 1, static_cast<size_t>(s.rows.cols()));
    flann::Matrix<int> indices(&idx[static_cast<size_t>(i) * static_cast<size_t>(kk)], 1, static_cast<size_t>(kk));
    flann::Matrix<float> dists(&dist[static_cast<size_t>(i) * static_cast<size_t>(kk)], 1, static_cast<size_t>(kk));
    index.knnSearch(query, indices, dists, static_cast<size_t>(kk), params);
  }
  for (Eigen::Index i = 0; i < ns; ++i)
    for (int r = 0; r < kk; ++r) {
      const size_t at = static_cast<size_t>(i) * static_cast<size_t>(kk) + static_cast<size_t>(r);
      if (idx[at] < 0)
        continue;
      matches.source.push_back(s.index[static_cast<size_t>(i)]);
      matches.target.push_back(t.index[static_cast<size_t>(idx[at])]);
      matches.squared_distance.push_back(dist[at]);
    }
  return matches;
}

FeatureMatches matchFeatures(const FeatureMatrix& source, const FeatureMatrix& target,
                             const std::vector<char>* source_valid, const std::vector<char>* target_valid,
                             const MatchOptions& options)
{
  if (source.rows() > 0 && target.rows() > 0 && source.cols() != target.cols())
    throw std::invalid_argument("source and target descriptors differ in length (" + std::to_string(source.cols()) +
                                " vs " + std::to_string(target.cols()) + ")");
  if (source_valid && source_valid->size() != static_cast<size_t>(source.rows()))
    throw std::invalid_argument("source validity mask does not match the number of source descriptors");
  if (target_valid && target_valid->size() != static_cast<size_t>(target.rows()))
    throw std::invalid_argument("target validity mask does not match the number of target descriptors");

  FeatureMatches matches;
  const Compact s = compact(source, source_valid), t = compact(target, target_valid);
  if (s.rows.rows() == 0 || t.rows.rows() == 0)
    return matches;
  const std::vector<int> forward = nearestAny(s.rows, t.rows, options);
  std::vector<int> backward;
  if (options.mutual)
    backward = nearestAny(t.rows, s.rows, options);
  for (size_t i = 0; i < forward.size(); ++i) {
    const int j = forward[i];
    if (j < 0 || (options.mutual && backward[static_cast<size_t>(j)] != static_cast<int>(i)))
      continue;
    matches.source.push_back(s.index[i]);
    matches.target.push_back(t.index[static_cast<size_t>(j)]);
    matches.squared_distance.push_back((s.rows.row(static_cast<Eigen::Index>(i)) - t.rows.row(j)).squaredNorm());
  }
  return matches;
}

} // namespace frontend
} // namespace pcl_dgr
